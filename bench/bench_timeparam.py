"""Benchmark the time laws: eq. (8) NLP vs TOPP-RA, and the jerk-limited ruckig / jerk_nlp vs TOPP-RA.

Two Markdown tables. First, eq. (8) NLP (CasADi/IPOPT) against TOPP-RA on synthetic 10-DOF
paths of ~500 and ~2,000 points: durations, their relative difference, wall-clock stage
times. Second, the jerk-limited plugins against TOPP-RA on synthetic lift-offs whose
curvature varies along them (``synthetic_liftoff``) and, with ``--run RUN``, on a run
folder's own C-space path (read from its cache through run.json; e.g. the folder
``make run`` wrote): durations, their ratio to TOPP-RA's, the worst jerk ratio against the
robot's jerk limits, stage times. Exits 1 when ``jerk_nlp`` is above 1.10 × TOPP-RA on a
run's path (issue #24's target).

    .venv/bin/python bench/bench_timeparam.py [--run RUN]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from propcover.core.testing import run_stage
from propcover.plugins.timeparam.casadi_nlp import CasadiNlpTimeParam
from propcover.plugins.timeparam.jerk_limited import RuckigTimeParam
from propcover.plugins.timeparam.jerk_nlp import JerkNlpTimeParam
from propcover.plugins.timeparam.synthetic import synthetic_liftoff, synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam
from propcover.plugins.verify.checks import hermite_extrema, jerk_check

TARGET = 1.10  # jerk-limited duration / TOPP-RA's on the default scene (issue #24)


def timed(cls, params, inputs):
    t0 = time.perf_counter()
    tr = run_stage(cls, params, inputs)["trajectory"]
    return tr, time.perf_counter() - t0


def run_path(run: Path):
    """(path, robot) of a finished run folder, from its cache."""
    from propcover.experiments.report import run_output

    return run_output(run, "path", "path"), run_output(run, "robot", "robot")


def jerk_table(cases: list[tuple[str, object, object]]) -> bool:
    """The jerk-limited plugins against TOPP-RA; True if jerk_nlp meets TARGET on every run path."""
    print("\n| path | TOPP-RA T [s] | ruckig T [s] | jerk_nlp T [s] | ruckig / TOPP-RA | jerk_nlp / TOPP-RA | "
          "max jerk ratio ruckig / jerk_nlp | stage [s] TOPP-RA / ruckig / jerk_nlp |")
    print("|---|---|---|---|---|---|---|---|")
    ok = True
    for label, path, robot in cases:
        inputs = {"path": path, "robot": robot}
        (ref, t_ref), (rk, t_rk), (jn, t_jn) = (timed(c, {}, inputs) for c in
                                                (ToppraTimeParam, RuckigTimeParam, JerkNlpTimeParam))
        jr = [jerk_check(t, np.asarray(robot.jerk_max), 0.005).ratio for t in (rk, jn)]
        r_rk, r_jn = rk.duration_s / ref.duration_s, jn.duration_s / ref.duration_s
        print(f"| {label} | {ref.duration_s:.2f} | {rk.duration_s:.2f} | {jn.duration_s:.2f} | {r_rk:.3f} | "
              f"{r_jn:.3f} | {jr[0]:.3f} / {jr[1]:.3f} | {t_ref:.1f} / {t_rk:.1f} / {t_jn:.1f} |")
        if label.startswith("run ") and r_jn > TARGET:
            ok = False
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, action="append", default=[],
                    help="a finished run folder whose path the jerk-limited table also times (repeatable)")
    a = ap.parse_args(argv)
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
    cases = [(f"synthetic_liftoff({n})", synthetic_liftoff(n), robot) for n in (60, 120)]
    cases += [(f"run {r.name}", *run_path(r)) for r in a.run]
    ok = jerk_table(cases)
    if a.run:
        print(f"\njerk_nlp {'within' if ok else 'NOT within'} {TARGET} × TOPP-RA on every run path")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
