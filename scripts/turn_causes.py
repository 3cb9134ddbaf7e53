#!/usr/bin/env python
"""Where a plan's sharp turns come from (issue #27, point 1).

Counts the turns of ``metrics.json``'s ``sharp_turns`` (the same rule:
``propcover.plugins.verify.metrics.count_sharp_turns``, on each contact segment's tool
positions of ``path.csv``) and gives each one cause, the first that applies:

- ``join``: the turn is on, or next to, a configuration of a piecewise-linear f_S edge or
  an island walk (a path row with no sample point): the tour joins two pieces there;
- ``cluster``: an edge into or out of the turn changes cluster (a boundary of the guide);
- ``row change``: an edge changes isoline inside a cluster;
- ``in isoline``: all three points on one isoline: the tour doubles back or zig-zags
  along a row; ``reversal`` says how many of these turn by more than 150°.

Reads the run folder's ``path.csv``, ``metrics.json`` and, from the run's cache
(``run.json``), the samples (isoline ids) and clusters. Usage::

    python scripts/turn_causes.py RUN [RUN ...]        # one table row per run, then the total
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from propcover.core.errors import PropcoverError

CAUSES = ("join", "cluster", "row change", "in isoline")


def load(run: Path) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(metrics, tool positions (N, 3), point ids (N,), segment per row, contact flag per row,
    isoline id per sample, cluster id per sample)."""
    from propcover.experiments.report import run_output

    metrics = json.loads((run / "metrics.json").read_text())
    with open(run / "path.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    tool = np.array([[float(r["tool_x"]), float(r["tool_y"]), float(r["tool_z"])] for r in rows])
    pid = np.array([int(r["point_id"]) for r in rows])
    seg = np.array([int(r["segment"]) for r in rows])
    contact = np.array([r["kind"] == "contact" for r in rows])
    samples = run_output(run, "samples", "samples")
    clusters = run_output(run, "clusters", "clusters")
    return metrics, tool, pid, seg, contact, np.asarray(samples.isoline_id), np.asarray(clusters.labels)


def causes(run: Path) -> tuple[Counter, int, int]:
    """(turns per cause, reversals among 'in isoline', metrics.json's sharp_turns)."""
    from propcover.plugins.verify.metrics import turn_angles

    metrics, tool, pid, seg, contact, iso, lab = load(run)
    thr = float(metrics.get("sharp_turn_threshold_deg", 30.0))
    out: Counter = Counter()
    reversals = 0
    for s in np.unique(seg):
        rows = np.flatnonzero((seg == s) & contact)
        kept, angles = turn_angles(tool[rows])  # the verifier's rule (thinning, angle)
        kept = rows[kept]
        for a, b, c, ang in zip(kept[:-2], kept[1:-1], kept[2:], angles):
            if ang <= thr:
                continue
            if np.any(pid[a:c + 1] < 0):  # the rows between the three kept ones, dropped repeats included
                out["join"] += 1
                continue
            pa, pb, pc = pid[a], pid[b], pid[c]
            if lab[pa] != lab[pb] or lab[pb] != lab[pc]:
                out["cluster"] += 1
            elif iso[pa] != iso[pb] or iso[pb] != iso[pc]:
                out["row change"] += 1
            else:
                out["in isoline"] += 1
                reversals += ang > 150.0
    return out, reversals, int(metrics["sharp_turns"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders (path.csv, metrics.json, run.json)")
    args = ap.parse_args(argv)
    total: Counter = Counter()
    print("| run | sharp turns | " + " | ".join(CAUSES) + " | of which reversals (> 150°) |")
    print("|---|---|" + "---|" * (len(CAUSES) + 1))
    rev_total = 0
    for run in args.runs:
        for f in ("path.csv", "metrics.json", "run.json"):
            if not (run / f).is_file():
                print(f"error: {run / f} does not exist (a finished run folder is needed)", file=sys.stderr)
                return 2
        try:
            c, rev, n = causes(run)
        except PropcoverError as exc:  # e.g. the run's cache entries are gone
            print(f"error: {exc}", file=sys.stderr)
            return 2
        if sum(c.values()) != n:
            print(f"error: {run}: counted {sum(c.values())} turns, metrics.json says {n}", file=sys.stderr)
            return 1
        total += c
        rev_total += rev
        print(f"| {run.name} | {n} | " + " | ".join(str(c[k]) for k in CAUSES) + f" | {rev} |")
    if len(args.runs) > 1:
        print(f"| all | {sum(total.values())} | " + " | ".join(str(total[k]) for k in CAUSES) + f" | {rev_total} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
