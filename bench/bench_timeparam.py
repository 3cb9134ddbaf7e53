"""Benchmark: eq. (8) NLP (CasADi/IPOPT) vs TOPP-RA on synthetic 10-DOF paths of ~500 and ~2,000 points.

Prints a Markdown table: trajectory durations, their relative difference, and wall-clock
solve times (whole stage run: spline, solve, resampling). Run: `.venv/bin/python bench/bench_timeparam.py`.
"""
from __future__ import annotations

import time

import numpy as np

from propcover.core.testing import run_stage
from propcover.plugins.timeparam.casadi_nlp import CasadiNlpTimeParam
from propcover.plugins.timeparam.synthetic import synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam
from propcover.plugins.verify.checks import hermite_extrema


def timed(cls, params, inputs):
    t0 = time.perf_counter()
    tr = run_stage(cls, params, inputs)["trajectory"]
    return tr, time.perf_counter() - t0


def main() -> None:
    robot = synthetic_robot()
    print("| points | knots | TOPP-RA T [s] | NLP T [s] | NLP init=toppra T [s] | ΔT NLP vs TOPP-RA | "
          "TOPP-RA solve [s] | NLP solve [s] | NLP (init toppra) solve [s] | max v/v_max | max a/a_max |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n_points in (500, 2000):
        path = synthetic_path(n_points, n_sweeps=4)
        inputs = {"path": path, "robot": robot}
        ref, t_ref = timed(ToppraTimeParam, {}, inputs)
        nlp, t_nlp = timed(CasadiNlpTimeParam, {"init": "profile"}, inputs)
        nlp2, t_nlp2 = timed(CasadiNlpTimeParam, {"init": "toppra"}, inputs)
        v_ext, _, a_ext, _ = hermite_extrema(nlp)
        vr = max(np.max(v_ext / nlp.vel_max), np.max(np.abs(nlp.xi_dot_u) / nlp.vel_max))
        ar = max(np.max(a_ext / nlp.acc_max), np.max(np.abs(nlp.xi_ddot_u) / nlp.acc_max))
        rel = (nlp.duration_s - ref.duration_s) / ref.duration_s
        print(f"| {len(path.xi)} | {len(ref.t)} | {ref.duration_s:.2f} | {nlp.duration_s:.2f} | {nlp2.duration_s:.2f} | "
              f"{100 * rel:+.3f} % | {t_ref:.2f} | {t_nlp:.2f} | {t_nlp2:.2f} | {vr:.5f} | {ar:.5f} |")


if __name__ == "__main__":
    main()
