"""Computation time of one Test 2 run (three blades, paper IV): cold, warm, and after a rudder change.

Runs ``propcover run +experiment=test2 scene.rudder_angle_deg=A`` three times on a fresh
cache (a temporary folder, or ``--cache DIR``):

1. cold: nothing cached;
2. warm: the same run again (every node a cache hit);
3. rudder: ``scene.rudder_angle_deg=B`` — the propeller's sampling, connectivity and
   clustering must be reused (cache hits), everything downstream of the rudder recomputed.

Prints a Markdown table of the run's wall time, the stages' own seconds (run.json), the
nodes computed / reused, and the main metrics; exits 1 if the warm run computed anything
or the rudder change recomputed the propeller's sampling or clustering. The paper took
4,311 s per Test 2 run on an Intel i9 (3.2 GHz). Takes ~15-25 min on 2 cores.

    .venv/bin/python bench/bench_test2.py [--angle 10] [--changed-angle -10] [--cache DIR] [OVERRIDE ...]

OVERRIDEs are passed to every run (e.g. ``tour_gtsp=lkh_warm``, the LL tour's fast budget).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from timing import propcover_run

PROPELLER_NODES = ("samples", "connectivity", "clusters")  # must not depend on the rudder


def run(cache: Path, out: Path, angle: float, overrides: list[str]) -> tuple[dict, dict, float]:
    """One ``propcover run`` of Test 2 at ``angle`` → (run.json, metrics.json, wall seconds)."""
    doc, wall = propcover_run(["+experiment=test2", f"scene.rudder_angle_deg={angle:g}", *overrides], cache, out)
    return doc, json.loads((out / "metrics.json").read_text()), wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--angle", type=float, default=10.0, help="rudder angle of the cold and warm runs [deg]")
    ap.add_argument("--changed-angle", type=float, default=-10.0, help="rudder angle of the third run [deg]")
    ap.add_argument("--cache", type=Path, help="cache folder (default: a fresh temporary one)")
    ap.add_argument("overrides", nargs="*", help="config overrides for every run, e.g. tour_gtsp=lkh_warm")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="propcover-bench-test2-") as tmp:
        cache = a.cache or Path(tmp) / "cache"
        rows, ok, per_node, cold_s = [], True, {}, None
        for label, angle in (("cold", a.angle), ("warm", a.angle), ("rudder changed", a.changed_angle)):
            doc, m, wall = run(cache, Path(tmp) / label.replace(" ", "_"), angle, a.overrides)
            nodes = doc["nodes"]
            per_node[label] = {n: r["seconds"] for n, r in nodes.items()}
            cold_s = doc["seconds"] if cold_s is None else cold_s
            computed = [n for n, r in nodes.items() if not r["hit"]]
            stage_s = sum(r["seconds"] for r in nodes.values())
            if label == "warm" and computed:
                ok = False
                print(f"warm run computed {computed}: expected all hits", file=sys.stderr)
            if label == "rudder changed" and any(n in computed for n in PROPELLER_NODES):
                ok = False
                print(f"rudder change recomputed {[n for n in computed if n in PROPELLER_NODES]}", file=sys.stderr)
            reused = [n for n in PROPELLER_NODES if n in nodes and nodes[n]["hit"]]
            rows.append([label, f"{angle:g}", f"{wall:.1f}", f"{doc['seconds']:.1f}",
                         f"{100 * doc['seconds'] / cold_s:.0f} %", f"{stage_s:.1f}",
                         f"{len(computed)} / {len(nodes)}", ", ".join(reused) or "–",
                         f"{m['lift_offs']} / {m['components']}", f"{m['covered_points']} / {m['total_points']}",
                         str(m["verified"])])
    head = ["run", "rudder [°]", "wall [s] (process)", "run.json seconds", "of cold", "Σ stage seconds",
            "nodes computed / all", "propeller nodes reused", "lift-offs / components", "covered / total",
            "verified"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print("\nper node [s]:\n")
    labels = list(per_node)
    print("| node | " + " | ".join(labels) + " |")
    print("|---|" + "---|" * len(labels))
    for n in per_node[labels[0]]:
        print(f"| {n} | " + " | ".join(f"{per_node[k].get(n, float('nan')):.2f}" for k in labels) + " |")
    print(f"\npaper: 4311 ± 40 s per Test 2 run (Intel i9 3.2 GHz); here: {os.cpu_count()} cores")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
