"""Motion-check throughput on a run's own path: one segment at a time vs batched, and shortcuts.

    .venv/bin/python bench/bench_motion_checks.py [RUN_FOLDER]

Reads the run's robot, collision model and C-space path from its cache (``run.json``), then
times, in CPU seconds (process time, best of 3; on a shared machine
this is what one core spends):

* ``motion_valid`` on every consecutive pair of path rows, one call each (what RRT-Connect's
  OMPL callback does per motion);
* ``motions_valid`` on all of them in one batched call (what f_lin's motion check does), and
  whether every answer equals ``motion_valid``'s;
* ``path_valid`` of the lift-off stretches (the assembly's re-check);
* ``shorten`` (partial shortcuts) of each lift-off stretch, ``attempts`` 150, seeded.

Without an argument it takes the newest run folder under ``runs/`` (what ``make run``
writes) and says so; with none there, it says what to run and exits 0. Exits 1 if a batched
answer differs from the one-at-a-time answer.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def best(fn, repeat: int = 3) -> tuple[float, object]:
    """(best CPU time [s] of ``repeat`` calls, the last result)."""
    t_best, out = np.inf, None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        t_best = min(t_best, time.process_time() - t)
    return t_best, out


def newest_run(root: Path) -> Path | None:
    found = sorted((p.parent for p in root.glob("**/path.csv") if (p.parent / "run.json").exists()),
                   key=lambda p: p.stat().st_mtime)
    return found[-1] if found else None


def load(run: Path):
    """(robot spec, collision model, path configurations (N, n), kind of each row (N,)) of a run folder."""
    from propcover.experiments.report import run_output

    path = run_output(run, "path", "path")
    kinds = np.asarray(path.segment_kind)[np.asarray(path.segment)]
    return run_output(run, "robot", "robot"), run_output(run, "collision", "collision"), np.asarray(path.xi), kinds


def stretches(kinds: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) row ranges of the lift-off segments, with the contact rows at each end."""
    out, k = [], 0
    while k < len(kinds):
        if kinds[k] == "liftoff":
            a = k
            while k < len(kinds) and kinds[k] == "liftoff":
                k += 1
            out.append((max(0, a - 1), min(len(kinds), k + 1)))
        k += 1
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", nargs="?", type=Path, help="run folder (default: the newest under runs/)")
    a = ap.parse_args(argv)
    run = a.run
    if run is None:
        run = newest_run(Path("runs"))
        if run is None:
            print("bench_motion_checks: no run folder given and none under runs/; run `make run` first, or pass one")
            return 0
        print(f"(the newest run under runs/: {run})")
    from propcover.motion.shorten import ShortenParams, shorten
    from propcover.plugins.collision.checker import CollisionChecker

    from propcover.core.errors import PropcoverError

    try:
        robot, model, X, kinds = load(run)
    except PropcoverError as exc:
        print(f"bench_motion_checks: {exc}", file=sys.stderr)
        return 1
    ck = CollisionChecker(model, robot)
    ck.lipschitz()
    A, B = X[:-1], X[1:]
    t_one, one = best(lambda: np.array([ck.motion_valid(x, y) for x, y in zip(A, B)]))
    t_batch, batch = best(lambda: ck.motions_valid(A, B))
    same = bool(np.array_equal(one, batch))
    parts = stretches(kinds)
    t_pv, pv = best(lambda: [ck.path_valid(X[s:e]) for s, e in parts])
    t_sh, _ = best(lambda: [shorten(X[s:e], ck, ShortenParams(attempts=150), seed=k) for k, (s, e) in
                            enumerate(parts)], repeat=1)
    print(f"run {run}: {len(X)} path rows, {len(parts)} lift-off stretch(es), {len(robot.sphere_radius)} spheres")
    print("| check | calls | CPU [s] | per call [ms] |\n|---|---|---|---|")
    print(f"| motion_valid, one segment per call | {len(A)} | {t_one:.3f} | {1e3 * t_one / max(1, len(A)):.2f} |")
    print(f"| motions_valid, all segments in one call | 1 | {t_batch:.3f} | {1e3 * t_batch:.1f} |")
    print(f"| path_valid of the lift-off stretches | {len(parts)} | {t_pv:.3f} | "
          f"{1e3 * t_pv / max(1, len(parts)):.1f} |")
    print(f"| shorten, 150 attempts per stretch | {len(parts)} | {t_sh:.3f} | {1e3 * t_sh / max(1, len(parts)):.0f} |")
    print(f"\nbatched answers equal one-at-a-time: {'yes' if same else 'NO'} "
          f"({int(one.sum())} of {len(one)} segments valid; lift-off stretches valid: {sum(map(bool, pv))} of {len(pv)})")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
