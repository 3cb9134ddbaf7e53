"""Export and rerun logging of a scene (SurfaceSet + ObstacleSet), shared by all scene plugins."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet

SURFACE_RGBA = (60, 170, 90, 255)
OBSTACLE_RGBA = (150, 150, 160, 255)
RUDDER_RGBA = (190, 120, 60, 255)
NO_GO_RGBA = (220, 40, 40, 60)


def scene_bounds(surfaces: SurfaceSet, obstacles: ObstacleSet, margin_m: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box around every mesh, grown by ``margin_m`` (to draw half-spaces)."""
    pts = [v for v in list(surfaces.vertices) + list(obstacles.vertices) if len(v)]
    if not pts:
        return np.full(3, -margin_m), np.full(3, margin_m)
    allp = np.concatenate(pts)
    return allp.min(0) - margin_m, allp.max(0) + margin_m


def no_go_box(region: dict[str, Any], lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """A no-go region as an axis-aligned box (min, max), half-spaces clipped to [lo, hi].

    Returns None for a half-space whose normal is not along an axis (not drawable as a box).
    """
    if region["type"] == "box":
        return np.asarray(region["min"], float), np.asarray(region["max"], float)
    n = np.asarray(region["normal"], float)
    axis = np.flatnonzero(np.abs(n) > 1e-12)
    if len(axis) != 1:
        return None
    i = int(axis[0])
    bmin, bmax = lo.copy(), hi.copy()
    bound = float(region["offset"]) / n[i]  # forbidden where n_i·p_i > offset
    if n[i] > 0:
        bmin[i] = bound
        bmax[i] = max(hi[i], bound + 0.1)
    else:
        bmax[i] = bound
        bmin[i] = min(lo[i], bound - 0.1)
    return bmin, bmax


def export_scene(surfaces: SurfaceSet, obstacles: ObstacleSet, folder: Path) -> list[Path]:
    """scene/<surface>.stl, scene/<obstacle>.stl and scene/no_go.json under ``folder``."""
    import trimesh

    out = Path(folder) / "scene"
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for names, verts, faces in ((surfaces.names, surfaces.vertices, surfaces.faces),
                                (obstacles.names, obstacles.vertices, obstacles.faces)):
        for name, V, F in zip(names, verts, faces):
            path = out / f"{name}.stl"
            trimesh.Trimesh(V, F, process=False).export(path)
            written.append(path)
    path = out / "no_go.json"
    path.write_text(json.dumps({"frame": "world", "units": "m", "regions": obstacles.no_go}, indent=2))
    written.append(path)
    return written


def log_scene(surfaces: SurfaceSet, obstacles: ObstacleSet, rec: Any, path: str) -> None:
    """Surfaces, obstacles and no-go boxes to a rerun recording (rerun-sdk 0.41)."""
    import rerun as rr

    def mesh(entity: str, V: np.ndarray, F: np.ndarray, rgba: tuple[int, ...]) -> None:
        rec.log(entity, rr.Mesh3D(vertex_positions=V.astype(np.float32), triangle_indices=F.astype(np.uint32),
                                  albedo_factor=rgba), static=True)

    for name, V, F in zip(surfaces.names, surfaces.vertices, surfaces.faces):
        mesh(f"{path}/surfaces/{name}", V, F, SURFACE_RGBA)
    for name, V, F, R in zip(surfaces.names, surfaces.vertices, surfaces.faces, surfaces.root_vertices):
        rec.log(f"{path}/surfaces/{name}/root", rr.Points3D(V[R], radii=0.003, colors=[(250, 200, 0)]), static=True)
    for name, V, F in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        mesh(f"{path}/obstacles/{name}", V, F, RUDDER_RGBA if "rudder" in name else OBSTACLE_RGBA)
    lo, hi = scene_bounds(surfaces, obstacles)
    for region in obstacles.no_go:
        box = no_go_box(region, lo, hi)
        if box is None:
            continue
        bmin, bmax = box
        rec.log(f"{path}/no_go/{region.get('name', 'region')}",
                rr.Boxes3D(mins=[bmin], sizes=[bmax - bmin], colors=[NO_GO_RGBA], labels=[region.get("name", "")]),
                static=True)
