"""LKH trial budgets on the planner's own GTSPs: seconds and tour cost per (runs, max_trials).

    .venv/bin/python bench/bench_lkh_budget.py [RUN_FOLDER ...]

Reads each run folder's ``gtsp/hl.gtsp`` and ``gtsp/ll.gtsp`` (the HL and LL instances the
run solved, written by the ``guide`` / ``tour`` stages) and solves them with
``lkh_noon_bean`` at several budgets. Without arguments it takes the newest run under ``runs/``
(what ``make run`` writes) and says so; with none there, it says what to run and exits 0.
The costs are those of the GTSP-LIB files (integers, ``write_gtsp``), so compare them within
a row; ``+x`` is the excess over the row's best. The default of the guide and the tour is 3 runs
× N trials cold (N = ATSP nodes); ``tour_gtsp=lkh_warm`` is 3 × 100 warm-started (docs/stages/gtsp.md). CPU seconds
are given too for the cold budgets (LKH runs in-process; a warm one runs in a child process
and shows its wall time only): the machine may be shared.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from propcover.plugins.gtsp import read_gtsp, solve_with_stats

# (runs, max_trials, warm start); 0 trials = max(ATSP nodes, 100). (3, 0, cold) is the default of the guide
# and the tour, (3, 100, warm) tour_gtsp=lkh_warm's (docs/stages/gtsp.md).
BUDGETS = [(1, 30, True), (1, 100, True), (3, 100, True), (1, 100, False), (3, 0, False)]


def newest_run(root: Path) -> Path | None:
    """The most recently modified run folder under ``root`` with GTSP files, or None."""
    found = sorted((p.parent.parent for p in root.glob("**/gtsp/ll.gtsp")), key=lambda p: p.stat().st_mtime)
    return found[-1] if found else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", type=Path, help="run folders (default: the newest under runs/)")
    a = ap.parse_args(argv)
    folders = a.runs
    if not folders:
        newest = newest_run(Path("runs"))
        if newest is None:
            print("bench_lkh_budget: no run folder given and none under runs/; run `make run` first, or pass "
                  "run folders (each with gtsp/hl.gtsp and gtsp/ll.gtsp)")
            return 0
        print(f"(newest run under runs/: {newest})\n")
        folders = [newest]
    head = " | ".join(f"{r} × {t or 'N'}{' warm' if w else ''}" for r, t, w in BUDGETS)
    print(f"| run | instance | sets / nodes | {head} |")
    print("|---|---|---|" + "---|" * len(BUDGETS))
    for folder in folders:
        for name in ("hl", "ll"):
            path = folder / "gtsp" / f"{name}.gtsp"
            if not path.is_file():
                print(f"bench_lkh_budget: {path} does not exist (a run folder has gtsp/hl.gtsp and gtsp/ll.gtsp)",
                      file=sys.stderr)
                return 1
            inst = read_gtsp(path)
            cells = []
            for runs, trials, warm in BUDGETS:
                t0, c0 = time.perf_counter(), time.process_time()
                res = solve_with_stats(inst, "lkh_noon_bean", runs=runs, max_trials=trials, initial_tour=warm)
                cpu = None if warm else time.process_time() - c0  # a warm LKH runs in a child process
                cells.append((res.tour.cost, time.perf_counter() - t0, cpu))
            best = min(c for c, _, _ in cells)
            row = " | ".join(f"{w:.1f} s{'' if cpu is None else f' ({cpu:.1f} CPU)'}, "
                             f"{'best' if c == best else f'+{c - best:.6g}'}" for c, w, cpu in cells)
            print(f"| {folder.name} | {name} | {inst.n_sets} / {inst.n_nodes} | {row} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
