"""Growth curve of a whole plan with the propeller's size (issue #23): points, time, memory, quality.

Runs ``propcover run`` once per diameter on one cache (a temporary folder, or ``--cache DIR``):

* 0.8 m: Test 2 (``+experiment=test2``, the paper's three-blade propeller and rudder);
* 1.6, 3.2, 6.0 m: the five-blade ship design (``scene=bseries_ship_1m6``, ``bseries_ship_3m2``,
  ``bseries_ship``) at Test 2's 3.5 cm spacing, the vehicle's box around the scene, clusters
  per blade and at most 8 IK families per cluster (the HL pairs grow with their square).

Every size plans its LL tour in windows (``tour_gtsp=windowed``: one LL-GTSP over every point
does not scale). Prints a Markdown table (points, wall time, the slowest nodes, peak resident
memory of the runner and its workers, lift-offs / components, covered points, area coverage,
verified) and the exponent of wall time against points fitted over the sizes run (the issue's
goal: ≤ 1.2). Exits 1 if a run fails or is not verified.

    .venv/bin/python bench/bench_scale.py [--sizes 0.8,1.6] [--angle 17] [--cache DIR] [OVERRIDE ...]

Measured: the 1.6 m plan took 4,373 s on 2 cores (stop 40, docs/examples.md "Ship-size propellers",
with what does not run yet at 3.2 and 6 m).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

from timing import propcover_run

SHIP = ["sampler.spacing_m=0.035", "clusterer.scope=surface", "ik.max_families=8", "robot.workspace_padding_m=1.5"]
SIZES: dict[str, list[str]] = {
    "0.8": ["+experiment=test2"],
    "1.6": ["scene=bseries_ship_1m6", *SHIP],
    "3.2": ["scene=bseries_ship_3m2", *SHIP],
    "6.0": ["scene=bseries_ship", *SHIP, "collision.fine_spacing_m=0.01", "collision.max_nodes=80000000",
            "collision.fine_max_nodes=40000000"],
}


def run(cache: Path, out: Path, args: list[str]) -> tuple[dict, dict, float]:
    """One ``propcover run`` → (run.json, metrics.json, wall seconds); exits on a failed run
    (one that is not verified fails too: its run.json says so)."""
    doc, wall = propcover_run(args, cache, out)
    return doc, json.loads((out / "metrics.json").read_text()), wall


def peak_mb(doc: dict) -> float:
    """The largest node figure of runner + workers resident memory [MiB] (run.json memory_mb)."""
    best = 0.0
    for r in doc["nodes"].values():
        m = r.get("memory_mb") or {}
        best = max(best, float(m.get("main") or 0.0) + float(m.get("workers") or 0.0))
    return best


def exponent(points: list[float], seconds: list[float]) -> float | None:
    """Least-squares slope of log(seconds) against log(points); None below two sizes."""
    if len(points) < 2:
        return None
    x = [math.log(p) for p in points]
    y = [math.log(s) for s in seconds]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxx = sum((a - mx) ** 2 for a in x)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sxx if sxx else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="0.8,1.6", help=f"diameters to run, of {', '.join(SIZES)} [m]")
    ap.add_argument("--angle", type=float, default=17.0, help="rudder angle [deg]")
    ap.add_argument("--cache", type=Path, help="cache folder (default: a fresh temporary one)")
    ap.add_argument("overrides", nargs="*", help="config overrides for every run")
    a = ap.parse_args(argv)
    sizes = [s.strip() for s in a.sizes.split(",") if s.strip()]
    unknown = [s for s in sizes if s not in SIZES]
    if unknown:
        ap.error(f"unknown size(s) {unknown}; known: {', '.join(SIZES)}")
    rows, pts, secs, ok = [], [], [], True
    with tempfile.TemporaryDirectory(prefix="propcover-bench-scale-") as tmp:
        cache = a.cache or Path(tmp) / "cache"
        for s in sizes:
            args = [*SIZES[s], f"scene.rudder_angle_deg={a.angle:g}", "tour_gtsp=windowed", *a.overrides]
            doc, m, wall = run(cache, Path(tmp) / f"d{s}", args)
            slow = sorted(doc["nodes"].items(), key=lambda kv: -kv[1]["seconds"])[:3]
            ok &= bool(m["verified"])
            pts.append(float(m["total_points"]))
            secs.append(doc["seconds"])
            rows.append([s, str(m["total_points"]), f"{doc['seconds']:.0f}",
                         ", ".join(f"{n} {r['seconds']:.0f}" for n, r in slow), f"{peak_mb(doc):.0f}",
                         f"{m['lift_offs']} / {m['components']}", f"{m['covered_points']}",
                         f"{m['area_coverage']:.3f}", str(m["verified"])])
    head = ["D [m]", "points", "run [s]", "slowest nodes [s]", "peak memory [MiB]", "lift-offs / components",
            "covered", "area coverage", "verified"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    k = exponent(pts, secs)
    print(f"\nfitted exponent of run time against points: {k:.2f} (goal ≤ 1.2)" if k is not None else
          "\none size: no exponent")
    print(f"{os.cpu_count()} cores; rudder {a.angle:g}°; overrides: {' '.join(a.overrides) or 'none'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
