"""Scenes planned from their meshes and from a simulated noisy scan of them (scene=point_cloud).

Two cases (``--scene``, default both):

* ``wok``: the fixed-base example, ``+experiment=ur5_wok`` against ``+experiment=ur5_wok_scan``
  (examples/ur5_wok/scan.xyz: 3 mm apart, σ = 2 mm, 50 strays); ~3 min on 2 cores;
* ``propeller``: the default scene (``propcover run``, as ``make run``) against
  ``+experiment=propeller_scan`` on the default scene's simulated scan
  (``plugins/scene/simulated_scan.py``: σ = 2 mm, blades 3 mm, hub 4 mm, rudder 5 mm apart,
  six 1.5 cm holes in the blades, 100 strays, scanner normals); ~15 min on 2 cores.

Each runs on a fresh cache (a temporary folder, or ``--cache DIR``) from the repository's root
and prints a Markdown table: the reconstruction (triangles, area, Hausdorff distances between
each scanned surface and the mesh surface nearest it) and the plans (covered points, area
coverage, lift-offs, verified, trajectory time, joint movement, wall time). Exits 1 unless
every scan's plan verifies with area coverage within 5 % of its mesh run's and the same
lift-offs (issue #26). The covered fraction of each run's own sample points is printed beside
it: the two surfaces hold different points, so it is not the criterion.

    .venv/bin/python bench/bench_point_cloud.py [--scene wok|propeller|both] [--cache DIR]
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


def run(overrides: list[str], cache: Path, out: Path) -> tuple[dict, float]:
    exe = Path(sys.executable).with_name("propcover")
    env = dict(os.environ, PROPCOVER_CACHE=str(cache))
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), "run", *overrides, f"hydra.run.dir={out}"], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.stderr.write(p.stderr[-3000:])
        raise SystemExit(f"bench_point_cloud: propcover run {' '.join(overrides)} failed (exit {p.returncode})")
    return json.loads((out / "metrics.json").read_text()), wall


def _distance(mesh, P: np.ndarray) -> np.ndarray:
    import open3d as o3d

    s = o3d.t.geometry.RaycastingScene()
    s.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)), o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    return s.compute_distance(o3d.core.Tensor(np.asarray(P, np.float32))).numpy()


def hausdorff(a, b, n: int = 20000) -> tuple[float, float]:
    """(max distance of a's samples to b, of b's to a) [m] for trimesh meshes a, b."""
    import trimesh

    pa = trimesh.sample.sample_surface_even(a, n, seed=1)[0]
    pb = trimesh.sample.sample_surface_even(b, n, seed=2)[0]
    return float(_distance(b, pa).max()), float(_distance(a, pb).max())


def compare(label: str, mesh_over: list[str], scan_over: list[str], mesh_names: list[str], scan_names: list[str],
            cache: Path, tmp: Path) -> bool:
    m_mesh, w_mesh = run(mesh_over, cache, tmp / f"{label}-mesh")
    m_scan, w_scan = run(scan_over, cache, tmp / f"{label}-scan")
    import trimesh

    load = lambda d, names: {n: trimesh.load(str(d / "scene" / f"{n}.stl")) for n in names}  # noqa: E731
    true, rec = load(tmp / f"{label}-mesh", mesh_names), load(tmp / f"{label}-scan", scan_names)
    print(f"\n### {label}\n\n| | mesh | scan (scene=point_cloud) |\n|---|---|---|")
    for name, r in rec.items():
        t_name = min(true, key=lambda n: np.linalg.norm(true[n].vertices.mean(axis=0) - r.vertices.mean(axis=0)))
        t = true[t_name]
        h_rt, h_tr = hausdorff(r, t)
        print(f"| {t_name} / {name}: triangles | {len(t.faces)} | {len(r.faces)} |")
        print(f"| {t_name} / {name}: area [m²] | {t.area:.4f} | {r.area:.4f} ({100 * (r.area / t.area - 1):+.1f} %) |")
        print(f"| {t_name} / {name}: Hausdorff scan→mesh / mesh→scan [mm] | – | {1000 * h_rt:.1f} / {1000 * h_tr:.1f} |")
    for row, key, f in (("covered / total points", None, None), ("area coverage [%]", "area_coverage", 100.0),
                        ("tool lift-offs", "lift_offs", 1), ("trajectory time [s]", "trajectory_time_s", 1),
                        ("joint movement [rad]", "joint_movement_rad", 1)):
        if key is None:
            print(f"| {row} | {m_mesh['covered_points']} / {m_mesh['total_points']} | "
                  f"{m_scan['covered_points']} / {m_scan['total_points']} |")
        else:
            print(f"| {row} | {m_mesh[key] * f:.4g} | {m_scan[key] * f:.4g} |")
    print(f"| verified | {m_mesh['verified']} | {m_scan['verified']} |")
    print(f"| wall time [s] | {w_mesh:.0f} | {w_scan:.0f} (its own cache entries) |")
    frac = lambda m: m["covered_points"] / m["total_points"]  # noqa: E731  (the scan's surfaces hold other points)
    print(f"| covered fraction [%] | {100 * frac(m_mesh):.1f} | {100 * frac(m_scan):.1f} |")
    for key in ("surface_pieces", "components", "dropped_points"):
        print(f"| {key.replace('_', ' ')} | {m_mesh.get(key, '–')} | {m_scan.get(key, '–')} |")
    ok = (m_scan["verified"] is True and m_scan["lift_offs"] == m_mesh["lift_offs"]
          and m_scan["area_coverage"] >= 0.95 * m_mesh["area_coverage"])
    print(f"\n{label}: " + ("passed: the scan's plan verifies, area coverage within 5 %, same lift-offs" if ok else
                           "FAILED: the scan's plan does not verify, or is not within 5 % area coverage / equal "
                           "lift-offs of the mesh run"))
    return ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", choices=("wok", "propeller", "both"), default="both")
    ap.add_argument("--cache", type=Path, help="cache folder (default: a fresh temporary one)")
    a = ap.parse_args(argv)
    ok = True
    with tempfile.TemporaryDirectory(prefix="propcover-bench-pc-") as tmp_:
        tmp = Path(tmp_)
        cache = a.cache or tmp / "cache"
        if a.scene in ("wok", "both"):
            ok &= compare("wok", ["+experiment=ur5_wok"], ["+experiment=ur5_wok_scan"], ["wok"], ["wok"], cache, tmp)
        if a.scene in ("propeller", "both"):
            from propcover.plugins.scene.simulated_scan import default_scene_scan, write_xyzn

            P, N = default_scene_scan()
            write_xyzn(tmp / "propeller.xyzn", P, N)
            ok &= compare("propeller", [], ["+experiment=propeller_scan", f"scene.path={tmp / 'propeller.xyzn'}"],
                          ["blade_0", "blade_1", "blade_2"], ["surface_0", "surface_1", "surface_2"], cache, tmp)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
