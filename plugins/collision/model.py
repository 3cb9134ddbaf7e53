"""Building a CollisionModel from an ObstacleSet, and logging it to rerun.

Shared by the ``sdf_grid`` and ``fcl`` plugins (they differ only in whether a grid is
computed).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.stage import Stage
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.collision.geometry import (
    ExactSDF,
    GridSDF,
    LayeredSDF,
    MeshSDF,
    check_no_go,
    exact_signed_distance,
    grid_nodes,
    is_watertight,
    mesh_boxes,
)
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.robot.artifacts import RobotSpec

CHUNK_NODES = 1_000_000  # nodes per Open3D call (bounded memory)


def check_obstacles(obstacles: ObstacleSet) -> None:
    """Refuse obstacle meshes with NaN/inf vertices or face indices out of range."""
    if not (len(obstacles.names) == len(obstacles.vertices) == len(obstacles.faces)):
        raise InputError(f"obstacle set: {len(obstacles.names)} names, {len(obstacles.vertices)} vertex arrays, "
                         f"{len(obstacles.faces)} face arrays (must be equal)")
    for name, v, f in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
            raise InputError(f"obstacle {name!r}: vertices must be finite (V,3), got shape {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or f.min() < 0 or f.max() >= len(v):
            raise InputError(f"obstacle {name!r}: faces must be (F,3) indices into {len(v)} vertices")
    check_no_go(obstacles.no_go)


def grid_bounds(obstacles: ObstacleSet, bounds_min: Sequence[float], bounds_max: Sequence[float],
                padding_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The workspace box: explicit bounds, or the meshes' bounding box padded by ``padding_m``."""
    if bounds_min or bounds_max:
        lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
        if lo.shape != (3,) or hi.shape != (3,):
            raise ConfigError(f"collision bounds_min/bounds_max need 3 numbers each, got {list(bounds_min)} / "
                              f"{list(bounds_max)}")
        if np.any(hi <= lo):
            raise ConfigError(f"collision bounds_max {hi.tolist()} must exceed bounds_min {lo.tolist()}")
        return lo, hi
    if not obstacles.vertices:
        raise ConfigError("collision: no obstacle meshes to size the grid from; give bounds_min and bounds_max")
    allv = np.concatenate(obstacles.vertices)
    return allv.min(axis=0) - padding_m, allv.max(axis=0) + padding_m


def build_grid(mesh: MeshSDF, no_go: Sequence[dict], lo: np.ndarray, hi: np.ndarray, spacing_m: float,
               max_nodes: int, track: Any = None, what: str = "SDF grid",
               param: str = "spacing_m", boxes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """f_SDF at the nodes of a regular grid covering [lo, hi]: (origin (3,), grid float32).
    ``boxes``: the meshes' bounding boxes, to skip mesh queries where a no-go region is nearer
    (same values, see :func:`exact_signed_distance`)."""
    shape = tuple(int(np.ceil((hi[k] - lo[k]) / spacing_m)) + 1 for k in range(3))
    total = shape[0] * shape[1] * shape[2]
    if total > max_nodes:
        cap = "fine_max_nodes" if param == "fine_spacing_m" else "max_nodes"
        raise ConfigError(f"collision {what} of {shape} = {total:,} nodes exceeds {cap} = {max_nodes:,}: "
                          f"raise {param} (now {spacing_m}) or shrink the bounds {lo.tolist()} .. {hi.tolist()}")
    origin = np.asarray(lo, dtype=np.float64)
    grid = np.empty(shape, dtype=np.float32)
    slab = max(1, CHUNK_NODES // (shape[1] * shape[2]))
    starts = list(range(0, shape[0], slab))
    it = track(starts, total=len(starts), desc=what) if track else starts
    for s in it:
        ix = slice(s, min(s + slab, shape[0]))
        pts = grid_nodes(origin, spacing_m, shape, ix)
        grid[ix] = exact_signed_distance(pts, mesh, no_go, boxes).reshape(-1, shape[1], shape[2]).astype(np.float32)
    return origin, grid


def validation_points(obstacles: ObstacleSet, lo: np.ndarray, hi: np.ndarray, count: int, spread_m: float,
                      seed: int) -> np.ndarray:
    """Random points: half uniform in the box, half near obstacle vertices (within ``spread_m``)."""
    rng = np.random.default_rng(seed)
    n_near = count // 2 if obstacles.vertices else 0
    uni = rng.uniform(lo, hi, size=(count - n_near, 3))
    if not n_near:
        return uni
    allv = np.concatenate(obstacles.vertices)
    near = allv[rng.integers(0, len(allv), n_near)] + rng.uniform(-spread_m, spread_m, size=(n_near, 3))
    return np.clip(np.concatenate([uni, near]), lo, hi)


def _face_keys(V: np.ndarray, F: np.ndarray) -> set[bytes]:
    """Each triangle as its sorted corner coordinates (rounded to 1 µm), to find shared faces."""
    corners = np.round(np.asarray(V, float)[np.asarray(F, np.int64)] * 1e6).astype(np.int64)  # (F, 3, 3)
    order = np.lexsort(corners.transpose(2, 0, 1)[::-1], axis=-1)
    corners = np.take_along_axis(corners, order[..., None], axis=1)
    return {row.tobytes() for row in corners.reshape(len(F), 9)}


def with_surfaces(obstacles: ObstacleSet, surfaces: SurfaceSet | None) -> tuple[ObstacleSet, list[bool]]:
    """The obstacles plus the surfaces to clean (``surface:<name>``; open meshes are thin
    shells): no robot body may enter the blade it cleans, only its contact face (not a body)
    touches it. A surface whose every triangle is already an obstacle's (a generated blade
    face on its blade solid) adds nothing and is left out, so the distance queries do not
    search the same triangles twice. Returns the set and which entries are surfaces."""
    if surfaces is None or not surfaces.names:
        return obstacles, [False] * len(obstacles.names)
    known: set[bytes] = set()
    for V, F in zip(obstacles.vertices, obstacles.faces):
        known |= _face_keys(V, F)
    names, verts, faces = list(obstacles.names), list(obstacles.vertices), list(obstacles.faces)
    is_surface = [False] * len(names)
    for n, V, F in zip(surfaces.names, surfaces.vertices, surfaces.faces):
        if _face_keys(V, F) <= known:
            continue
        names.append(f"surface:{n}")
        verts.append(V)
        faces.append(F)
        is_surface.append(True)
    merged = ObstacleSet(names=names, vertices=verts, faces=faces, no_go=list(obstacles.no_go))
    return merged, is_surface


def fine_box(surfaces: SurfaceSet, padding_m: float, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The surfaces' bounding box padded by ``padding_m``, within [lo, hi] (None if empty)."""
    allv = np.concatenate([np.asarray(v, float) for v in surfaces.vertices])
    flo = np.maximum(allv.min(axis=0) - padding_m, lo)
    fhi = np.minimum(allv.max(axis=0) + padding_m, hi)
    return (flo, fhi) if np.all(fhi > flo) else None


def make_model(obstacles: ObstacleSet, method: str, p: Any, track: Any = None,
               surfaces: SurfaceSet | None = None) -> CollisionModel:
    """The CollisionModel for ``method`` ("sdf_grid" or "fcl") with params ``p``; with
    ``surfaces``, they are obstacles too and (sdf_grid, ``fine_spacing_m`` > 0) get a finer grid."""
    check_obstacles(obstacles)
    obstacles, is_surface = with_surfaces(obstacles, surfaces)
    verts = [np.asarray(v, dtype=np.float64) for v in obstacles.vertices]
    faces = [np.asarray(f, dtype=np.int64) for f in obstacles.faces]
    closed = [is_watertight(v, f) for v, f in zip(verts, faces)]
    fine: dict[str, Any] = {}
    if method == "sdf_grid":
        mesh = MeshSDF(verts, faces, closed, occupancy_rays=p.occupancy_rays)
        lo, hi = grid_bounds(obstacles, p.bounds_min, p.bounds_max, p.padding_m)
        boxes = mesh_boxes(verts)
        origin, grid = build_grid(mesh, obstacles.no_go, lo, hi, p.spacing_m, p.max_nodes, track, boxes=boxes)
        spacing = float(p.spacing_m)
        top = origin + spacing * (np.array(grid.shape) - 1)
        q = validation_points(obstacles, origin, top, p.validation_points, 2 * spacing, p.seed)
        err = float(np.max(np.abs(GridSDF(origin, spacing, grid)(q) - exact_signed_distance(q, mesh, obstacles.no_go))))
        box = fine_box(surfaces, p.fine_padding_m, origin, top) if surfaces is not None and surfaces.names and \
            p.fine_spacing_m > 0 else None
        if box is not None:
            f_origin, f_grid = build_grid(mesh, obstacles.no_go, box[0], box[1], p.fine_spacing_m, p.fine_max_nodes,
                                          track, what="fine SDF grid", param="fine_spacing_m", boxes=boxes)
            f_top = f_origin + p.fine_spacing_m * (np.array(f_grid.shape) - 1)
            fq = validation_points(obstacles, f_origin, f_top, p.validation_points, 2 * p.fine_spacing_m, p.seed + 1)
            fq = fq[np.all((fq >= f_origin) & (fq <= f_top), axis=1)]
            f_err = float(np.max(np.abs(GridSDF(f_origin, p.fine_spacing_m, f_grid)(fq)
                                        - exact_signed_distance(fq, mesh, obstacles.no_go)))) if len(fq) else 0.0
            fine = {"fine_origin": f_origin, "fine_spacing_m": float(p.fine_spacing_m), "fine_grid": f_grid,
                    "fine_error_m": f_err}
    else:
        origin, grid, spacing, err = np.zeros(3), np.zeros((0, 0, 0), np.float32), 0.0, 0.0
    return CollisionModel(
        method=method,
        obstacle_names=list(obstacles.names),
        vertices=verts,
        faces=faces,
        watertight=closed,
        no_go=[dict(r) for r in obstacles.no_go],
        grid_origin=origin,
        spacing_m=spacing,
        grid=grid,
        grid_error_m=err,
        motion_step_m=float(p.motion_step_m),
        motion_min_step_m=float(p.motion_min_step_m),
        planning_margin_m=float(p.planning_margin_m),
        is_surface=is_surface,
        **fine,
    )


def notes_for(model: CollisionModel, robot: RobotSpec) -> tuple[list[str], list[str]]:
    """(notes for the user: open obstacle meshes; details for run.json: the grids, their
    errors, and a vehicle position box reaching outside the grid, which is conservative)."""
    notes: list[str] = []
    open_ = [n for n, w, s in zip(model.obstacle_names, model.watertight, model.is_surface or [False] * len(
        model.obstacle_names)) if not w and not s]
    if open_:
        notes.append(f"open (non-watertight) obstacle meshes treated as thin shells, unsigned distance: {open_}")
    details = _grid_details(model, robot)
    return notes, details


def _grid_details(model: CollisionModel, robot: RobotSpec) -> list[str]:
    notes: list[str] = []
    if model.method == "sdf_grid":
        notes.append(f"SDF grid {tuple(model.grid.shape)} at {model.spacing_m} m; max |grid − exact| on "
                     f"validation points {model.grid_error_m * 1000:.2f} mm")
        if model.fine_grid.size:
            notes.append(f"fine SDF grid {tuple(model.fine_grid.shape)} at {model.fine_spacing_m} m over the surfaces; "
                         f"max |grid − exact| {model.fine_error_m * 1000:.2f} mm")
        if robot.floating_base:
            lo = model.grid_origin
            hi = lo + model.spacing_m * (np.array(model.grid.shape) - 1)
            if np.any(robot.pos_lower[:3] < lo) or np.any(robot.pos_upper[:3] > hi):
                notes.append(f"vehicle position limits {robot.pos_lower[:3].tolist()} .. {robot.pos_upper[:3].tolist()} "
                             f"reach outside the SDF grid {lo.round(3).tolist()} .. {hi.round(3).tolist()}: "
                             "outside it distances are lower bounds (conservative)")
    return notes


def _colour(d: np.ndarray, scale_m: float) -> np.ndarray:
    """Red inside (d < 0), white at the surface, blue far outside."""
    t = np.clip(np.abs(d) / scale_m, 0.0, 1.0)
    rgb = np.empty((len(d), 3))
    neg = d < 0
    rgb[neg] = np.c_[np.ones(neg.sum()), 1 - t[neg], 1 - t[neg]]
    rgb[~neg] = np.c_[1 - t[~neg], 1 - t[~neg], np.ones((~neg).sum())]
    return (rgb * 255).astype(np.uint8)


def sdf_slice(model: CollisionModel, sdf: Any, axis: int = 2, resolution: int = 160) -> tuple[np.ndarray, np.ndarray]:
    """Points (K,3) on the mid-plane normal to ``axis`` of the workspace and their f_SDF."""
    if model.method == "sdf_grid":
        lo = model.grid_origin
        hi = lo + model.spacing_m * (np.array(model.grid.shape) - 1)
    else:
        allv = np.concatenate(model.vertices) if model.vertices else np.zeros((1, 3))
        lo, hi = allv.min(axis=0) - 0.3, allv.max(axis=0) + 0.3
    a, b = [k for k in range(3) if k != axis]
    A, B = np.meshgrid(np.linspace(lo[a], hi[a], resolution), np.linspace(lo[b], hi[b], resolution), indexing="ij")
    pts = np.empty((A.size, 3))
    pts[:, a], pts[:, b], pts[:, axis] = A.ravel(), B.ravel(), 0.5 * (lo[axis] + hi[axis])
    return pts, np.asarray(sdf(pts), dtype=np.float64)


def layered_sdf(model: CollisionModel) -> LayeredSDF:
    """The model's grids as one lookup: the fine grid (if any) where it reaches, else the
    coarse one, each with its worst-case error bound (see ``checker.grid_error_bound``)."""
    from propcover.plugins.collision.checker import grid_error_bound

    fine = []
    if model.fine_grid.size:
        e = max(float(model.fine_error_m), 0.5 * np.sqrt(3.0) * float(model.fine_spacing_m))
        fine.append((GridSDF(model.fine_origin, model.fine_spacing_m, model.fine_grid), e))
    return LayeredSDF(GridSDF(model.grid_origin, model.spacing_m, model.grid), grid_error_bound(model), fine)


def lookup_for(model: CollisionModel) -> Any:
    """A callable f_SDF(points): the grids' trilinear lookup, or exact for an fcl model."""
    if model.method == "sdf_grid":
        grids = layered_sdf(model)
        return lambda points: grids(points)[0]
    return ExactSDF(model.vertices, model.faces, model.watertight, model.no_go)


def _trilinear(grid: np.ndarray, origin: np.ndarray, spacing_m: float, points: np.ndarray) -> np.ndarray:
    """Trilinear f_SDF at ``points`` (K,3) straight from a grid, clamped to its box: for a few
    thousand points (the rerun slice), without :class:`GridSDF`'s re-layout of the whole grid."""
    u = np.clip((np.asarray(points, dtype=np.float64) - origin) / spacing_m, 0.0, np.array(grid.shape) - 1.0)
    i = np.minimum(np.floor(u).astype(np.int64), np.array(grid.shape) - 2)
    w = u - i
    out = np.zeros(len(u))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                wt = (w[:, 0] if dx else 1 - w[:, 0]) * (w[:, 1] if dy else 1 - w[:, 1]) * (w[:, 2] if dz else 1 - w[:, 2])
                out += wt * grid[i[:, 0] + dx, i[:, 1] + dy, i[:, 2] + dz]
    return out


def slice_lookup(model: CollisionModel) -> Any:
    """f_SDF(points) for the rerun slice: the fine grid where it reaches, else the coarse one
    (as :func:`layered_sdf`), or exact for an fcl model."""
    if model.method != "sdf_grid":
        return lookup_for(model)

    def f(points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        val = _trilinear(model.grid, model.grid_origin, model.spacing_m, p)
        if model.fine_grid.size:
            lo = np.asarray(model.fine_origin, dtype=np.float64)
            hi = lo + model.fine_spacing_m * (np.array(model.fine_grid.shape) - 1)
            inside = np.all((p >= lo) & (p <= hi), axis=1)
            if inside.any():
                val[inside] = _trilinear(model.fine_grid, lo, model.fine_spacing_m, p[inside])
        return val

    return f


def log_model(model: CollisionModel, rec: Any, path: str) -> None:
    """A horizontal f_SDF slice (coloured points) to rerun; the scene stage logs the meshes and
    no-go regions the model was built from (once, under ``/scene``)."""
    import rerun as rr

    pts, d = sdf_slice(model, slice_lookup(model))
    rec.log(f"{path}/sdf_slice", rr.Points3D(pts, colors=_colour(d, 0.3), radii=0.004))


@dataclass
class MotionParams:
    """Params both collision plugins share: motion checking and the planning margin."""

    motion_step_m: float = param(0.02, gt=0.0,
                                 help="Δ: max robot-sphere travel between checked states of a motion [m]")
    motion_min_step_m: float = param(0.0025, gt=0.0,
                                     help="finest Δ of the adaptive motion check [m] (discrete below)")
    planning_margin_m: float = param(0.002, ge=0.0, lt=0.01,
                                     help="planned states keep d_O > δ and clearance ≥ d_safe + δ [m] "
                                          "(absorbs the trajectory spline's deviation from the checked path)")

    def validate(self, where: str) -> None:
        if self.motion_min_step_m > self.motion_step_m:
            raise ConfigError(f"{where}: motion_min_step_m = {self.motion_min_step_m} must not exceed "
                              f"motion_step_m = {self.motion_step_m}")


class CollisionStage(Stage):
    """Base of the collision plugins (not registered): obstacles, surfaces, robot → collision
    model (the surfaces to clean are obstacles for every robot body too)."""

    family = "collision"
    inputs = {"obstacles": ObstacleSet, "surfaces": SurfaceSet, "robot": RobotSpec}
    outputs = {"collision": CollisionModel}

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        model = make_model(inputs["obstacles"], self.name, self.params, track=ctx.track, surfaces=inputs["surfaces"])
        notes, details = notes_for(model, inputs["robot"])
        for msg in notes:
            ctx.note(msg)
        for msg in details:
            ctx.detail(msg)
        return {"collision": model}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        log_model(outputs["collision"], rec, path)
