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
    BlockSDF,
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


def dense_shape(lo: np.ndarray, hi: np.ndarray, spacing_m: float) -> tuple[int, int, int]:
    """Nodes per axis of the dense grid covering [lo, hi] at ``spacing_m``."""
    return tuple(int(np.ceil((hi[k] - lo[k]) / spacing_m)) + 1 for k in range(3))


def _cap(param: str) -> str:
    """The node budget that goes with the spacing param ``param``."""
    return "fine_max_nodes" if param == "fine_spacing_m" else "max_nodes"


def build_grid(mesh: MeshSDF, no_go: Sequence[dict], lo: np.ndarray, hi: np.ndarray, spacing_m: float,
               max_nodes: int, track: Any = None, what: str = "SDF grid",
               param: str = "spacing_m", boxes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """f_SDF at the nodes of a regular grid covering [lo, hi]: (origin (3,), grid float32).
    ``boxes``: the meshes' bounding boxes, to skip mesh queries where a no-go region is nearer
    (same values, see :func:`exact_signed_distance`)."""
    shape = dense_shape(lo, hi, spacing_m)
    total = shape[0] * shape[1] * shape[2]
    if total > max_nodes:
        raise ConfigError(f"collision {what} of {shape} = {total:,} nodes exceeds {_cap(param)} = {max_nodes:,}: "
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


def build_blocks(mesh: MeshSDF, no_go: Sequence[dict], lo: np.ndarray, hi: np.ndarray, spacing_m: float,
                 block_cells: int, band_m: float, max_nodes: int, track: Any = None, what: str = "SDF blocks",
                 param: str = "spacing_m", boxes: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """f_SDF on the grid covering [lo, hi], stored in blocks of ``block_cells`` cells near the
    obstacles (:class:`~propcover.plugins.collision.geometry.BlockSDF`): (origin, index, blocks,
    bound). A block is stored when |f_SDF(centre)| ≤ ``band_m`` + its half-diagonal, i.e. when
    any point of it may be within ``band_m`` of an obstacle surface; the others keep the bound
    f(centre) ∓ half-diagonal. Stored nodes hold the exact values a dense grid would."""
    b = int(block_cells)
    nb = tuple(max(1, int(np.ceil((hi[k] - lo[k]) / (spacing_m * b)))) for k in range(3))
    origin = np.asarray(lo, dtype=np.float64)
    edge = spacing_m * b
    ci = np.stack(np.meshgrid(*[np.arange(n) for n in nb], indexing="ij"), axis=-1).reshape(-1, 3)
    centres = origin + (ci + 0.5) * edge
    half = 0.5 * np.sqrt(3.0) * edge
    d_c = np.concatenate([exact_signed_distance(centres[a:a + CHUNK_NODES], mesh, no_go, boxes)
                          for a in range(0, len(centres), CHUNK_NODES)])
    store = np.abs(d_c) <= band_m + half
    nodes = int(store.sum()) * (b + 1) ** 3
    if nodes > max_nodes:
        raise ConfigError(f"collision {what}: {int(store.sum()):,} blocks near the obstacles = {nodes:,} nodes exceed "
                          f"{_cap(param)} = {max_nodes:,}: raise {param} (now {spacing_m}) or narrow the band "
                          f"(now {band_m} m)")
    index = np.full(nb, -1, dtype=np.int32)
    kept = ci[store]
    index[kept[:, 0], kept[:, 1], kept[:, 2]] = np.arange(len(kept), dtype=np.int32)
    bound = np.where(d_c >= 0, d_c - half, d_c + half).astype(np.float32).reshape(nb)
    blocks = np.empty((len(kept), b + 1, b + 1, b + 1), dtype=np.float32)
    local = np.stack(np.meshgrid(*[np.arange(b + 1)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    per = max(1, CHUNK_NODES // len(local))
    starts = list(range(0, len(kept), per))
    it = track(starts, total=len(starts), desc=what) if track else starts
    for a in it:
        sel = kept[a:a + per]
        pts = origin + spacing_m * (sel[:, None, :] * b + local[None, :, :]).reshape(-1, 3)
        blocks[a:a + len(sel)] = exact_signed_distance(pts, mesh, no_go, boxes).reshape(len(sel), b + 1, b + 1, b + 1)
    return origin, index, blocks, bound


def use_blocks(storage: str, lo: np.ndarray, hi: np.ndarray, spacing_m: float, max_nodes: int) -> bool:
    """Whether a grid over [lo, hi] is stored in blocks: ``storage`` = blocks, or auto and the
    dense grid would exceed ``max_nodes`` (so every scene that fits keeps its dense grid)."""
    if storage != "auto":
        return storage == "blocks"
    shape = dense_shape(lo, hi, spacing_m)
    return shape[0] * shape[1] * shape[2] > max_nodes


def build_level(mesh: MeshSDF, no_go: Sequence[dict], lo: np.ndarray, hi: np.ndarray, spacing_m: float,
                p: Any, track: Any, boxes: np.ndarray, fine: bool = False
                ) -> tuple[np.ndarray, Any, np.ndarray, dict[str, np.ndarray]]:
    """One f_SDF grid over [lo, hi] (the coarse one, or with ``fine`` the one over the surfaces),
    dense or in blocks (:func:`use_blocks`; the block params are read only for blocks): (origin,
    its lookup, the dense grid (empty in blocks), the block fields ``block_index``, ``blocks``,
    ``block_bound`` (none when dense))."""
    what, param = ("fine SDF", "fine_spacing_m") if fine else ("SDF", "spacing_m")
    max_nodes = p.fine_max_nodes if fine else p.max_nodes
    if use_blocks(p.storage, lo, hi, spacing_m, max_nodes):
        band_m = p.fine_band_m if fine else p.narrow_band_m
        origin, index, stored, bound = build_blocks(mesh, no_go, lo, hi, spacing_m, p.block_cells, band_m, max_nodes,
                                                    track, what=f"{what} blocks", param=param, boxes=boxes)
        sdf = BlockSDF(origin, spacing_m, p.block_cells, index, stored, bound)
        return origin, sdf, np.zeros((0, 0, 0), np.float32), {"block_index": index, "blocks": stored,
                                                                "block_bound": bound}
    origin, grid = build_grid(mesh, no_go, lo, hi, spacing_m, max_nodes, track, what=f"{what} grid", param=param,
                              boxes=boxes)
    return origin, GridSDF(origin, spacing_m, grid), grid, {}


def grid_error(sdf: Any, q: np.ndarray, mesh: MeshSDF, no_go: Sequence[dict]) -> float:
    """max |grid − exact| on the points ``q`` where the grid holds nodes (a block grid's other
    points hold a bound, checked to be one)."""
    if not len(q):
        return 0.0
    exact = exact_signed_distance(q, mesh, no_go)
    if isinstance(sdf, BlockSDF):
        val, known = sdf.lookup(q)
        far = ~known
        bad = far & (((exact >= 0) & (val > exact + 1e-6)) | ((exact < 0) & (val < exact - 1e-6)))
        if bad.any():
            raise AssertionError(f"a block bound is not a bound at {q[bad][0].tolist()}: {val[bad][0]} vs {exact[bad][0]}")
        return float(np.max(np.abs(val[known] - exact[known]))) if known.any() else 0.0
    return float(np.max(np.abs(sdf(q) - exact)))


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
    blocks: dict[str, Any] = {}
    if method == "sdf_grid":
        mesh = MeshSDF(verts, faces, closed, occupancy_rays=p.occupancy_rays)
        lo, hi = grid_bounds(obstacles, p.bounds_min, p.bounds_max, p.padding_m)
        boxes = mesh_boxes(verts)
        spacing = float(p.spacing_m)
        origin, coarse, grid, stored = build_level(mesh, obstacles.no_go, lo, hi, spacing, p, track, boxes)
        blocks.update({f"grid_{k}": v for k, v in stored.items()})
        top = origin + spacing * (np.array(coarse.shape) - 1)
        q = validation_points(obstacles, origin, top, p.validation_points, 2 * spacing, p.seed)
        err = grid_error(coarse, q, mesh, obstacles.no_go)
        box = fine_box(surfaces, p.fine_padding_m, origin, top) if surfaces is not None and surfaces.names and \
            p.fine_spacing_m > 0 else None
        if box is not None:
            fs = float(p.fine_spacing_m)
            f_origin, f_sdf, f_grid, f_stored = build_level(mesh, obstacles.no_go, box[0], box[1], fs, p, track, boxes,
                                                            fine=True)
            blocks.update({f"fine_{k}": v for k, v in f_stored.items()})
            f_top = f_origin + fs * (np.array(f_sdf.shape) - 1)
            fq = validation_points(obstacles, f_origin, f_top, p.validation_points, 2 * fs, p.seed + 1)
            fq = fq[np.all((fq >= f_origin) & (fq <= f_top), axis=1)]
            f_err = grid_error(f_sdf, fq, mesh, obstacles.no_go)
            fine = {"fine_origin": f_origin, "fine_spacing_m": fs, "fine_grid": f_grid, "fine_error_m": f_err}
        if blocks:
            blocks["block_cells"] = int(p.block_cells)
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
        **blocks,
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
        notes.append(f"SDF grid {model.grid_shape()} at {model.spacing_m} m{_stored(model, False)}; max |grid − exact| "
                     f"on validation points {model.grid_error_m * 1000:.2f} mm")
        if model.has_fine:
            notes.append(f"fine SDF grid {model.grid_shape(True)} at {model.fine_spacing_m} m over the surfaces"
                         f"{_stored(model, True)}; max |grid − exact| {model.fine_error_m * 1000:.2f} mm")
        if robot.floating_base:
            lo, hi = model.grid_box()
            if np.any(robot.pos_lower[:3] < lo) or np.any(robot.pos_upper[:3] > hi):
                notes.append(f"vehicle position limits {robot.pos_lower[:3].tolist()} .. {robot.pos_upper[:3].tolist()} "
                             f"reach outside the SDF grid {lo.round(3).tolist()} .. {hi.round(3).tolist()}: "
                             "outside it distances are lower bounds (conservative)")
    return notes


def _stored(model: CollisionModel, fine: bool) -> str:
    """', N of M blocks stored (narrow band)' for a block grid, else ''."""
    index = model.fine_block_index if fine else model.grid_block_index
    if not index.size:
        return ""
    return (f", {int((index >= 0).sum()):,} of {index.size:,} blocks of {model.block_cells}³ cells stored "
            f"(narrow band, {int((index >= 0).sum()) * (model.block_cells + 1) ** 3:,} nodes)")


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
        lo, hi = model.grid_box()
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
    if model.has_fine:
        e = max(float(model.fine_error_m), 0.5 * np.sqrt(3.0) * float(model.fine_spacing_m))
        fine.append((model.fine_sdf(), e))
    return LayeredSDF(model.coarse_sdf(), grid_error_bound(model), fine)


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
    if model.block_cells:  # blocks: their own lookup (no re-layout to undo)
        return lookup_for(model)

    def f(points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        val = _trilinear(model.grid, model.grid_origin, model.spacing_m, p)
        if model.fine_grid.size:
            lo, hi = model.grid_box(fine=True)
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
