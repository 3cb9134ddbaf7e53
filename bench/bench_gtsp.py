"""GTSP backends: quality on GTSP-LIB and solve time on a planner-sized instance.

    .venv/bin/python bench/bench_gtsp.py [--seeds 5] [--time-limit 30] [--planner-time 4] [--quick]

Part 1: 39rat195 and 107si535 from ../shared/benchmarks/gtsplib (best-known costs in
best_known.csv): gap to the best known and seconds for each backend over several seeds.
Target: mean gap ≤ 0.5 % within 30 s per instance on one core.

Part 2: a planner-sized instance (500 sets of 1 node + 60 sets of 50 nodes = 3500 nodes;
random points in a 2 m cube, each 50-node set a cloud around its centre, costs = Euclidean
distance × (1 + 0.2·U) so that they are asymmetric), and the same instance with the paper's
tiered costs (edges longer than 0.35 m cost B = N·max(W_A) + ε plus their length: a
"lift-off" class). Solve time and the cost relative to the best tour any run found.

Wall seconds and CPU seconds (``time.process_time``; LKH runs in-process) are both given:
the machine may be shared, and CPU time is the one-core figure. Prints Markdown tables.
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.distance import cdist

from propcover.plugins.gtsp import GTSPInstance, check_tour, read_gtsp, solve_with_stats

BENCH = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "gtsplib"
if not BENCH.is_dir():
    BENCH = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "gtsplib"


def planner_instance(seed: int = 0, tiered: bool = False) -> GTSPInstance:
    """500 singleton sets + 60 sets of 50 nodes, Euclidean-ish asymmetric costs [m]."""
    rng = np.random.default_rng(seed)
    single = rng.uniform(0.0, 2.0, size=(500, 3))
    centres = rng.uniform(0.0, 2.0, size=(60, 3))
    clouds = centres[:, None, :] + rng.normal(0.0, 0.05, size=(60, 50, 3))
    P = np.vstack([single, clouds.reshape(-1, 3)])
    son = np.concatenate([np.arange(500), 500 + np.repeat(np.arange(60), 50)])
    D = cdist(P, P)
    C = D * (1.0 + 0.2 * rng.random(D.shape))
    if tiered:
        far = D > 0.35
        B = 560 * C[~far].max() + 1e-3
        C = np.where(far, B + C, C)
    np.fill_diagonal(C, 0.0)
    return GTSPInstance(set_of_node=son, cost=C, name="planner_tiered" if tiered else "planner")


def run(inst: GTSPInstance, backend: str, opts: dict) -> tuple[float, float, float, dict]:
    c0 = time.process_time()
    res = solve_with_stats(inst, backend, **opts)
    cpu = time.process_time() - c0
    assert check_tour(inst, res.tour.nodes) == []
    return res.tour.cost, res.seconds, cpu, res.stats


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=30.0, help="per-solve budget on GTSP-LIB [s]")
    ap.add_argument("--planner-time", type=float, default=4.0, help="per-solve budget on the planner instance [s]")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="what the glns time budget measures (LKH's TIME_LIMIT is CPU time)")
    ap.add_argument("--quick", action="store_true", help="2 seeds, shorter limits")
    ap.add_argument("--skip-lib", action="store_true")
    ap.add_argument("--skip-planner", action="store_true")
    a = ap.parse_args(argv)
    if a.quick:
        a.seeds, a.time_limit, a.planner_time = 2, 10.0, 3.0
    seeds = range(1, a.seeds + 1)
    # LKH: default trials (= ATSP nodes), TIME_LIMIT (CPU s, after the ascent) as a cap on the search
    lib_opts = {
        "lkh_noon_bean": lambda s: {"seed": s, "time_limit_s": a.time_limit},
        "glns": lambda s: {"seed": s, "time_limit_s": a.time_limit, "clock": a.clock},
    }
    if not a.skip_lib:
        best_known = {r["name"]: float(r["best_known"]) for r in csv.DictReader((BENCH / "best_known.csv").open())}
        print(f"## GTSP-LIB: gap to best known, {a.seeds} seeds, budget {a.time_limit:g} s per solve\n")
        print("| instance | sets / nodes | backend | best known | best found | mean gap % | max gap % "
              "| mean wall s | max wall s | mean CPU s |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for name in ("39rat195", "107si535"):
            inst = read_gtsp(BENCH / f"{name}.gtsp")
            bk = best_known[name]
            for backend, mk in lib_opts.items():
                rows = [run(inst, backend, mk(s)) for s in seeds]
                gaps = [100.0 * (c / bk - 1.0) for c, *_ in rows]
                print(f"| {name} | {inst.n_sets} / {inst.n_nodes} | {backend} | {bk:g} | "
                      f"{min(c for c, *_ in rows):g} | {np.mean(gaps):.3f} | {max(gaps):.3f} | "
                      f"{np.mean([w for _, w, _, _ in rows]):.1f} | {max(w for _, w, _, _ in rows):.1f} | "
                      f"{np.mean([c for _, _, c, _ in rows]):.1f} |", flush=True)
        print()
    if not a.skip_planner:
        t = a.planner_time
        plan_opts = {
            "glns": {"time_limit_s": t, "clock": a.clock},
            "lkh_noon_bean": {"max_trials": 20, "initial_period": 20, "time_limit_s": t},
        }
        print(f"## Planner-sized instance (500 × 1 + 60 × 50 nodes), budget {t:g} s per solve\n")
        print("| instance | backend | seed | cost | vs best found % | wall s | CPU s | notes |")
        print("|---|---|---|---|---|---|---|---|")
        for tiered in (False, True):
            inst = planner_instance(0, tiered)
            results = []
            for backend, opts in plan_opts.items():
                for s in (1, 2):
                    c, w, cpu, st = run(inst, backend, {"seed": s, **opts})
                    note = st.get("stopped_by", "") or (
                        f"LKH {st['lkh_seconds']:.1f} s, {'contiguous' if st['contiguous'] else 'repaired'}")
                    results.append((backend, s, c, w, cpu, note))
            ref = min(r[2] for r in results)
            for backend, s, c, w, cpu, note in results:
                print(f"| {inst.name} | {backend} | {s} | {c:.6g} | {100 * (c / ref - 1):.2f} | {w:.1f} | "
                      f"{cpu:.1f} | {note} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
