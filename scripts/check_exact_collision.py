#!/usr/bin/env python3
"""Check a run folder's trajectory with the exact geometry of the exported robot.

Reads only what the run hands out: ``scene/robot.urdf`` (its ``<collision>`` geometry,
loaded by pinocchio as coal shapes), every ``scene/*.stl`` mesh, ``trajectory.csv`` (t, ξ,
ξ̇ per row) and, if present, ``scene/no_go.json`` and ``scene/robot.srdf`` (link pairs that
may touch; every other two bodies on non-adjacent links are checked against each other). Between CSV rows it follows the cubic
Hermite interpolant of (t, ξ, ξ̇), resampled so that the tool frame moves at most
``--max-step-m`` and every joint at most ``--max-joint-step-rad`` between checked
configurations, and measures the exact distance (coal) from every collision body to every
mesh (broad phase: bounding spheres; see ``propcover.plugins.verify.exact``).

Passes (exit 0) when every body keeps a distance > 0 from every mesh and no-go region,
and the tool link's bodies (the tool body behind its contact face) keep at least
``--tool-margin-m``; otherwise names the closest pair and exits 1.

    .venv/bin/python scripts/check_exact_collision.py runs/2026-12-17/10-00-00
    .venv/bin/python scripts/check_exact_collision.py RUN --urdf other.urdf --json out.json
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

BASE = ["x", "y", "z", "roll", "pitch", "yaw"]


def read_trajectory(path: Path) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(DOF names, t (N,), ξ (N, n), ξ̇ (N, n)) from a trajectory.csv."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    names = [h for h in head[1:] if not h.startswith("d_") and h != "contact"]
    col = {h: i for i, h in enumerate(head)}
    X = data[:, [col[n] for n in names]]
    V = data[:, [col[f"d_{n}"] for n in names]]
    return names, data[:, col["t"]], X, V


def read_meshes(folder: Path) -> list:
    import trimesh

    from propcover.plugins.verify.exact import Mesh

    out = []
    for p in sorted(folder.glob("*.stl")):
        m = trimesh.load(str(p), force="mesh")
        out.append(Mesh(p.stem, np.asarray(m.vertices, float), np.asarray(m.faces, np.int64), "mesh",
                        bool(m.is_watertight)))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path, help="a propcover run folder (scene/robot.urdf, scene/*.stl, trajectory.csv)")
    ap.add_argument("--urdf", type=Path, help="check this URDF instead of the run's scene/robot.urdf")
    ap.add_argument("--srdf", type=Path, help="link pairs that may touch (default: the run's scene/robot.srdf if any)")
    ap.add_argument("--tool-frame", default="tool_link", help="the URDF frame of the tool (default tool_link)")
    ap.add_argument("--max-step-m", type=float, default=0.002, help="largest tool/base step between checks [m]")
    ap.add_argument("--max-joint-step-rad", type=float, default=0.005, help="largest joint step between checks [rad]")
    ap.add_argument("--tool-margin-m", type=float, default=0.001,
                    help="least distance of the tool link's bodies to every mesh [m] (default 0.001)")
    ap.add_argument("--band-m", type=float, default=0.05, help="exact distances below this are measured [m]")
    ap.add_argument("--json", type=Path, help="also write the result here")
    a = ap.parse_args(argv)
    from propcover.plugins.verify.exact import ExactChecker, RobotBodies, check_trajectory

    run = a.run_dir
    urdf = a.urdf or run / "scene" / "robot.urdf"
    for need in (urdf, run / "trajectory.csv"):
        if not need.exists():
            print(f"error: {need} does not exist (is {run} a propcover run folder?)", file=sys.stderr)
            return 2
    names, t, X, V = read_trajectory(run / "trajectory.csv")
    floating = names[:6] == BASE
    bodies = RobotBodies(urdf.read_text(), names, floating, a.tool_frame, package_dirs=[str(urdf.parent)])
    meshes = read_meshes(run / "scene")
    srdf = a.srdf or (run / "scene" / "robot.srdf")
    from propcover.plugins.robot.self_collision import read_srdf_disabled

    disabled = read_srdf_disabled(srdf) if srdf.exists() else []
    ng = run / "scene" / "no_go.json"
    no_go = json.loads(ng.read_text())["regions"] if ng.exists() else []
    rep = check_trajectory(ExactChecker(bodies, meshes, no_go, self_disabled=disabled), t, X, V, a.max_step_m, a.max_joint_step_rad, a.band_m)
    tool_links = {link for _, link in bodies.bodies if link == a.tool_frame}
    worst = rep.pairs[0] if rep.pairs else None
    tool = next((q for q in rep.pairs if q.link in tool_links and q.role == "mesh"), None) if tool_links else None
    ok = worst is None or worst.distance_m > 0
    ok_tool = tool is None or tool.distance_m >= a.tool_margin_m
    print(f"{run}: {rep.samples} configurations (tool steps ≤ {1000 * a.max_step_m:g} mm, joints ≤ "
          f"{1000 * a.max_joint_step_rad:g} mrad), {rep.pairs_measured} exact distances, "
          f"{len(bodies.bodies)} bodies × {len(meshes)} meshes + {len(no_go)} no-go regions")
    print(f"{'mesh (or body)':<28} {'closest body':<22} {'distance [mm]':>14} {'t [s]':>10}")
    seen = set()
    for p in rep.pairs:
        if p.mesh in seen:
            continue
        seen.add(p.mesh)
        print(f"{p.mesh:<28} {p.body:<22} {1000 * p.distance_m:>14.3f} {p.time_s:>10.2f}")
    if tool is not None:
        print(f"tool body ({a.tool_frame}) closest: {tool.body} to {tool.mesh}, {1000 * tool.distance_m:.3f} mm "
              f"at t = {tool.time_s:.2f} s (margin {1000 * a.tool_margin_m:g} mm)")
    if a.json:
        a.json.write_text(json.dumps({"passed": ok and ok_tool, **rep.to_json()}, indent=1) + "\n")
    if ok and ok_tool:
        print("passed: every collision body keeps a positive distance from every mesh"
              + (f", the tool body ≥ {1000 * a.tool_margin_m:g} mm" if tool is not None else ""))
        return 0
    bad = worst if not ok else tool
    print(f"FAILED: {bad.body} ({bad.link}) to {bad.mesh}: {1000 * bad.distance_m:.3f} mm at t = {bad.time_s:.2f} s",
          file=sys.stderr)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
