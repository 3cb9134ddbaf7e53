"""The fixed-base example planned from its mesh and from its simulated scan (scene=point_cloud).

Runs ``propcover run +experiment=ur5_wok`` and ``+experiment=ur5_wok_scan`` on a fresh cache
(a temporary folder, or ``--cache DIR``) from the repository's root and prints a Markdown
table: the reconstruction (triangles, area, Hausdorff distances between the scan's surface and
the mesh) and the plans (covered points, area coverage, lift-offs, verified, trajectory time,
joint movement, wall time). Exits 1 unless the scan's plan verifies with coverage within 5 %
of the mesh run's and the same lift-offs (issue #26). ~3 min on 2 cores.

    .venv/bin/python bench/bench_point_cloud.py [--cache DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def run(experiment: str, cache: Path, out: Path) -> tuple[dict, float]:
    exe = Path(sys.executable).with_name("propcover")
    env = dict(os.environ, PROPCOVER_CACHE=str(cache))
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), "run", f"+experiment={experiment}", f"hydra.run.dir={out}"], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.stderr.write(p.stderr[-3000:])
        raise SystemExit(f"bench_point_cloud: {experiment} failed (exit {p.returncode})")
    return json.loads((out / "metrics.json").read_text()), wall


def hausdorff(a_stl: Path, b_stl: Path, n: int = 20000) -> tuple[float, float]:
    """(max distance of a's samples to b, of b's to a) [m]."""
    import open3d as o3d
    import trimesh

    def dist(m: trimesh.Trimesh, P: np.ndarray) -> np.ndarray:
        s = o3d.t.geometry.RaycastingScene()
        s.add_triangles(o3d.core.Tensor(np.asarray(m.vertices, np.float32)), o3d.core.Tensor(np.asarray(m.faces, np.uint32)))
        return s.compute_distance(o3d.core.Tensor(np.asarray(P, np.float32))).numpy()

    a, b = trimesh.load(str(a_stl)), trimesh.load(str(b_stl))
    pa = trimesh.sample.sample_surface_even(a, n, seed=1)[0]
    pb = trimesh.sample.sample_surface_even(b, n, seed=2)[0]
    return float(dist(b, pa).max()), float(dist(a, pb).max())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", type=Path, help="cache folder (default: a fresh temporary one)")
    a = ap.parse_args(argv)
    import trimesh

    with tempfile.TemporaryDirectory(prefix="propcover-bench-pc-") as tmp:
        cache = a.cache or Path(tmp) / "cache"
        m_mesh, w_mesh = run("ur5_wok", cache, Path(tmp) / "mesh")
        m_scan, w_scan = run("ur5_wok_scan", cache, Path(tmp) / "scan")
        true, rec = ROOT / "examples" / "ur5_wok" / "wok.stl", Path(tmp) / "scan" / "scene" / "wok.stl"
        h_rt, h_tr = hausdorff(rec, true)
        tm, rm = trimesh.load(str(true)), trimesh.load(str(rec))
        print("| | mesh (wok.stl) | scan (scan.xyz → scene=point_cloud) |\n|---|---|---|")
        print(f"| surface triangles | {len(tm.faces)} | {len(rm.faces)} |")
        print(f"| surface area [m²] | {tm.area:.4f} | {rm.area:.4f} ({100 * (rm.area / tm.area - 1):+.1f} %) |")
        print(f"| Hausdorff scan→mesh / mesh→scan [mm] | – | {1000 * h_rt:.1f} / {1000 * h_tr:.1f} |")
        for label, key, f in (("covered / total points", None, None), ("area coverage [%]", "area_coverage", 100.0),
                              ("tool lift-offs", "lift_offs", 1), ("trajectory time [s]", "trajectory_time_s", 1),
                              ("joint movement [rad]", "joint_movement_rad", 1)):
            if key is None:
                print(f"| {label} | {m_mesh['covered_points']} / {m_mesh['total_points']} | "
                      f"{m_scan['covered_points']} / {m_scan['total_points']} |")
            else:
                print(f"| {label} | {m_mesh[key] * f:.4g} | {m_scan[key] * f:.4g} |")
        print(f"| verified | {m_mesh['verified']} | {m_scan['verified']} |")
        print(f"| wall time [s] | {w_mesh:.0f} | {w_scan:.0f} (its own cache; shares nothing with the mesh run) |")
        ok = (m_scan["verified"] is True and m_scan["lift_offs"] == m_mesh["lift_offs"]
              and m_scan["covered_points"] >= 0.95 * m_mesh["covered_points"]
              and m_scan["area_coverage"] >= 0.95 * m_mesh["area_coverage"])
        print("\npassed: the scan's plan verifies, coverage within 5 %, same lift-offs" if ok else
              "\nFAILED: the scan's plan is not within 5 % coverage / equal lift-offs of the mesh run")
        return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
