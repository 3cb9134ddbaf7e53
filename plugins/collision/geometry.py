"""Distance queries behind the collision model: exact (Open3D, python-fcl) and gridded.

* :func:`nogo_signed_distance`: exact signed distance to the union of no-go regions
  (boxes, halfspaces), analytic.
* :class:`MeshSDF`: exact signed distance to the obstacle meshes with Open3D's
  RaycastingScene: unsigned distance to all triangles in one scene, sign from the
  occupancy of each *watertight* mesh separately (Open3D's own sign counts ray crossings
  over the whole scene, which is wrong where closed meshes overlap, e.g. blade roots inside
  the hub). Open (non-watertight) meshes are thin shells: distance ≥ 0 everywhere.
* :class:`FclDistance`: exact point-to-mesh distances with python-fcl (broadphase over all
  meshes), for cross-checks and verification. fcl treats a mesh as a surface, so the
  sign (inside/outside) still comes from Open3D occupancy.
* :class:`GridSDF`: batched trilinear lookup of f_SDF sampled on a regular grid.
* :class:`BlockSDF`: the same grid stored only in blocks near the obstacles (a narrow band),
  for scenes whose full grid would not fit; elsewhere a certified bound per block.

Inside overlapping obstacles the depth reported is the distance to the nearest surface of
any obstacle (an underestimate of the true depth); the sign is always right, and outside
every obstacle the value is the exact distance of eq. (3).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from propcover.core.errors import InputError


# ----------------------------------------------------------------------------- no-go regions
def check_no_go(no_go: Sequence[dict]) -> None:
    """Raise InputError for a malformed no-go entry (naming it and the problem)."""
    for i, r in enumerate(no_go):
        name = r.get("name", f"#{i}")
        kind = r.get("type")
        if kind == "box":
            lo, hi = np.asarray(r.get("min", []), float), np.asarray(r.get("max", []), float)
            if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
                raise InputError(f"no-go box {name!r}: 'min' and 'max' must be 3 finite numbers, got {r}")
            if np.any(hi <= lo):
                raise InputError(f"no-go box {name!r}: max {hi.tolist()} must exceed min {lo.tolist()}")
        elif kind == "halfspace":
            nrm = np.asarray(r.get("normal", []), float)
            if nrm.shape != (3,) or not np.all(np.isfinite(nrm)) or np.linalg.norm(nrm) < 1e-12:
                raise InputError(f"no-go halfspace {name!r}: 'normal' must be a non-zero 3-vector, got {r}")
            if not np.isfinite(float(r.get("offset", np.nan))):
                raise InputError(f"no-go halfspace {name!r}: 'offset' must be a finite number, got {r}")
        else:
            raise InputError(f"no-go region {name!r}: type {kind!r} is not 'box' or 'halfspace'")


def nogo_signed_distance(points: np.ndarray, no_go: Sequence[dict]) -> np.ndarray:
    """Signed distance [m] from ``points`` (K,3) to the union of no-go regions (< 0 inside).

    Each region's value is exact; the union is the minimum (exact outside all regions).
    Returns +inf everywhere when there are no regions.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.full(len(p), np.inf)
    for r in no_go:
        if r["type"] == "box":
            lo, hi = np.asarray(r["min"], float), np.asarray(r["max"], float)
            c, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            q = np.abs(p - c) - half
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            inside = np.minimum(q.max(axis=1), 0.0)
            d = outside + inside
        else:  # halfspace: forbidden where normal·p > offset
            nrm = np.asarray(r["normal"], float)
            k = np.linalg.norm(nrm)
            d = (float(r["offset"]) - p @ nrm) / k
        np.minimum(out, d, out=out)
    return out


# ----------------------------------------------------------------------------- meshes
def is_watertight(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """Closed 2-manifold test (trimesh, with coincident vertices merged)."""
    import trimesh

    return bool(trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, np.int64), process=True).is_watertight)


def o3d_mesh(vertices: np.ndarray, faces: np.ndarray):
    """An Open3D tensor TriangleMesh (float32 positions, int32 indices) for a RaycastingScene."""
    import open3d as o3d

    m = o3d.t.geometry.TriangleMesh()
    m.vertex.positions = o3d.core.Tensor(np.ascontiguousarray(vertices, dtype=np.float32))
    m.triangle.indices = o3d.core.Tensor(np.ascontiguousarray(faces, dtype=np.int32))
    return m


class MeshSDF:
    """Exact signed distance to a set of triangle meshes (Open3D RaycastingScene)."""

    def __init__(self, vertices: Sequence[np.ndarray], faces: Sequence[np.ndarray],
                 watertight: Sequence[bool], occupancy_rays: int = 3) -> None:
        import open3d as o3d

        self._o3d = o3d
        self.rays = occupancy_rays
        self.all = o3d.t.geometry.RaycastingScene()
        self.closed = []  # (scene, bbox min, bbox max) of each watertight mesh
        for v, f, w in zip(vertices, faces, watertight):
            self.all.add_triangles(o3d_mesh(v, f))
            if w:
                s = o3d.t.geometry.RaycastingScene()
                s.add_triangles(o3d_mesh(v, f))
                v = np.asarray(v, float)
                self.closed.append((s, v.min(axis=0) - 1e-6, v.max(axis=0) + 1e-6))
        self.empty = len(vertices) == 0

    def unsigned(self, points: np.ndarray) -> np.ndarray:
        """Distance [m] to the nearest triangle of any mesh (float64, (K,))."""
        p = np.ascontiguousarray(np.asarray(points).reshape(-1, 3), dtype=np.float32)
        if self.empty:
            return np.full(len(p), np.inf)
        return self.all.compute_distance(self._o3d.core.Tensor(p)).numpy().astype(np.float64)

    def inside(self, points: np.ndarray) -> np.ndarray:
        """True where a point is inside any watertight mesh (majority of ``rays`` rays)."""
        p = np.ascontiguousarray(np.asarray(points).reshape(-1, 3), dtype=np.float32)
        occ = np.zeros(len(p), dtype=bool)
        for s, lo, hi in self.closed:  # only points in the mesh's bounding box can be inside it
            idx = np.flatnonzero(np.all((p >= lo) & (p <= hi), axis=1))
            if len(idx):
                t = self._o3d.core.Tensor(np.ascontiguousarray(p[idx]))
                occ[idx] |= s.compute_occupancy(t, nsamples=self.rays).numpy() > 0.5
        return occ

    def signed(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] to the meshes (< 0 inside a watertight mesh)."""
        d = self.unsigned(points)
        return np.where(self.inside(points), -d, d)


class FclDistance:
    """Exact point-to-mesh distances with python-fcl (one broadphase over all meshes)."""

    def __init__(self, vertices: Sequence[np.ndarray], faces: Sequence[np.ndarray]) -> None:
        import fcl

        self._fcl = fcl
        self.objects = []
        for v, f in zip(vertices, faces):
            bvh = fcl.BVHModel()
            bvh.beginModel(len(v), len(f))
            bvh.addSubModel(np.ascontiguousarray(v, dtype=np.float64), np.ascontiguousarray(f, dtype=np.int32))
            bvh.endModel()
            self.objects.append(fcl.CollisionObject(bvh, fcl.Transform()))
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        if self.objects:
            self.manager.registerObjects(self.objects)
            self.manager.setup()
        self.request = fcl.DistanceRequest(enable_nearest_points=False)
        self.probe = fcl.CollisionObject(fcl.Sphere(0.0), fcl.Transform())

    def point_distance(self, points: np.ndarray) -> np.ndarray:
        """Unsigned distance [m] from each point (K,3) to the nearest mesh triangle."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        out = np.full(len(p), np.inf)
        if not self.objects:
            return out
        for k in range(len(p)):
            self.probe.setTranslation(p[k])
            data = self._fcl.DistanceData(request=self.request)
            self.manager.distance(self.probe, data, self._fcl.defaultDistanceCallback)
            out[k] = max(data.result.min_distance, 0.0)
        return out


# ----------------------------------------------------------------------------- the grid
class GridSDF:
    """f_SDF sampled on a regular grid with batched trilinear lookup (float32).

    For speed the grid is re-laid out once as a "quad" array: for each node (i, j, k) the
    four values at (j, k), (j, k+1), (j+1, k), (j+1, k+1) are stored contiguously (16
    bytes), so one lookup is two gathers (x = i and i+1) instead of eight (about 2× faster
    than eight fancy-index gathers or scipy.ndimage.map_coordinates; memory 4× the grid).

    Points outside the grid get the value at the nearest grid point minus their distance
    to the grid box: a valid lower bound, since a signed distance is 1-Lipschitz. So a
    robot leaving the workspace looks closer to obstacles than it is, never farther.
    """

    def __init__(self, origin: np.ndarray, spacing_m: float, grid: np.ndarray) -> None:
        if grid.ndim != 3 or min(grid.shape) < 2:
            raise InputError(f"SDF grid must have at least 2 nodes per axis, got shape {grid.shape}")
        g = np.asarray(grid, dtype=np.float32)
        self.origin = np.asarray(origin, dtype=np.float32)
        self.h = np.float32(spacing_m)
        self.inv_h = np.float32(1.0 / spacing_m)
        nx, ny, nz = g.shape
        self.shape = g.shape
        q = np.zeros((nx, ny, nz, 4), dtype=np.float32)
        q[:, :-1, :-1, 0] = g[:, :-1, :-1]
        q[:, :-1, :-1, 1] = g[:, :-1, 1:]
        q[:, :-1, :-1, 2] = g[:, 1:, :-1]
        q[:, :-1, :-1, 3] = g[:, 1:, 1:]
        self.quad = q.reshape(-1, 4).view(np.dtype((np.void, 16))).ravel()
        self.sx, self.sy = ny * nz, nz
        self.u_max = np.array([nx - 1, ny - 1, nz - 1], dtype=np.float32)
        self.i_max = np.array([nx - 2, ny - 2, nz - 2], dtype=np.float32)
        self.strides = np.array([self.sx, self.sy, 1], dtype=np.float32)
        self.float_index = nx * ny * nz < 2**24

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] at ``points`` (K,3) → (K,) float32."""
        p = np.asarray(points).reshape(-1, 3)
        u = (p.astype(np.float32, copy=False) - self.origin) * self.inv_h
        # (column reductions of a (K,3) array are slow: compare elementwise instead)
        inside = bool(u.min() >= 0.0) and bool((u <= self.u_max).all()) if len(u) else True
        uc = u if inside else np.clip(u, 0.0, self.u_max)
        fl = np.floor(uc)
        np.minimum(fl, self.i_max, out=fl)  # cell index (float32), last cell at the top face
        f = uc - fl
        if self.float_index:  # flat index by one BLAS product, exact below 2**24 nodes
            base = (fl @ self.strides).astype(np.int32)
        else:
            i = fl.astype(np.int64)
            base = i[:, 0] * self.sx + i[:, 1] * self.sy + i[:, 2]
        a = self.quad.take(base).view(np.float32).reshape(-1, 4)  # x = i: (y,z) (0,0) (0,1) (1,0) (1,1)
        base += self.sx
        b = self.quad.take(base).view(np.float32).reshape(-1, 4)  # x = i + 1
        fz = f[:, 2:3]
        a2 = a[:, 0::2] + (a[:, 1::2] - a[:, 0::2]) * fz
        b2 = b[:, 0::2] + (b[:, 1::2] - b[:, 0::2]) * fz
        fy = f[:, 1]
        c0 = a2[:, 0] + (a2[:, 1] - a2[:, 0]) * fy
        c1 = b2[:, 0] + (b2[:, 1] - b2[:, 0]) * fy
        val = c0 + (c1 - c0) * f[:, 0]
        if not inside:
            du = u - uc
            val -= np.sqrt(np.einsum("ij,ij->i", du, du)) * self.h
        return val


class BlockSDF:
    """f_SDF on a regular grid stored in blocks of ``b`` × ``b`` × ``b`` cells, only near the obstacles.

    Block (I, J, K) holds the (b+1)³ nodes from node (I·b, J·b, K·b) on (neighbours share their
    face nodes), so a point is interpolated from its own block's nodes, exactly as a dense
    grid would (the same node values, the same trilinear weights). ``index[I, J, K]`` is the
    block's slot in ``blocks`` or −1 where it is not stored: there the block's ``bound`` answers,
    a certified bound on f_SDF anywhere in the block (outside the obstacles a lower bound
    d(centre) − half-diagonal ≥ the band; inside them an upper bound d(centre) + half-diagonal ≤
    −band), from the 1-Lipschitz property. ``known`` of :meth:`lookup` says which points came
    from stored nodes. Outside the grid box a point gets the value at the nearest box point minus
    its distance to the box, as :class:`GridSDF`.
    """

    def __init__(self, origin: np.ndarray, spacing_m: float, block_cells: int, index: np.ndarray,
                 blocks: np.ndarray, bound: np.ndarray) -> None:
        b = int(block_cells)
        if b < 1 or index.ndim != 3 or bound.shape != index.shape or blocks.shape[1:] != (b + 1,) * 3:
            raise InputError(f"block SDF: inconsistent storage (block_cells {b}, index {index.shape}, "
                             f"blocks {blocks.shape}, bound {bound.shape})")
        self.origin = np.asarray(origin, dtype=np.float64)
        self.h = float(spacing_m)
        self.b = b
        self.index = np.ascontiguousarray(index, dtype=np.int64)
        self.flat = np.ascontiguousarray(blocks, dtype=np.float32).reshape(-1)
        self.bound = np.asarray(bound, dtype=np.float32)
        self.shape = tuple(int(n) * b + 1 for n in index.shape)  # nodes per axis
        self.u_max = np.array(self.shape, dtype=np.float64) - 1.0
        n1 = b + 1
        self.strides = np.array([n1 * n1, n1, 1], dtype=np.int64)
        self.corner = np.array([dx * n1 * n1 + dy * n1 + dz for dx in (0, 1) for dy in (0, 1) for dz in (0, 1)])

    def lookup(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f_SDF (K,) float32, known (K,) bool) at ``points`` (K, 3): known where a stored block answered."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        u = (p - self.origin) / self.h
        uc = np.clip(u, 0.0, self.u_max)
        cell = np.minimum(np.floor(uc).astype(np.int64), np.array(self.shape) - 2)
        blk = cell // self.b
        slot = self.index[blk[:, 0], blk[:, 1], blk[:, 2]]
        known = slot >= 0
        val = self.bound[blk[:, 0], blk[:, 1], blk[:, 2]].astype(np.float32)
        k = np.flatnonzero(known)
        if len(k):
            local = cell[k] - blk[k] * self.b
            f = uc[k] - cell[k]
            base = slot[k] * (self.b + 1) ** 3 + local @ self.strides
            c = self.flat[base[:, None] + self.corner[None, :]].astype(np.float64)  # (k, 8): dx, dy, dz bits
            fz = f[:, 2:3]
            c4 = c[:, 0::2] + (c[:, 1::2] - c[:, 0::2]) * fz  # (dx, dy)
            fy = f[:, 1:2]
            c2 = c4[:, 0::2] + (c4[:, 1::2] - c4[:, 0::2]) * fy  # (dx)
            val[k] = (c2[:, 0] + (c2[:, 1] - c2[:, 0]) * f[:, 0]).astype(np.float32)
        out = np.flatnonzero(np.any(u != uc, axis=1))
        if len(out):
            val[out] -= (np.linalg.norm(u[out] - uc[out], axis=1) * self.h).astype(np.float32)
        return val, known

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """f_SDF [m] at ``points`` (K, 3) → (K,) float32 (a block's bound where it is not stored)."""
        return self.lookup(points)[0]


class LayeredSDF:
    """f_SDF from a coarse grid and finer grids over parts of it, with a per-point error bound.

    Each level is (GridSDF, its worst-case error [m], box lo, box hi). A point takes the value
    of the finest level whose box contains it (levels are given finest first), and that
    level's error bound; outside every fine box the coarse grid answers (a lower bound
    beyond its own box, see :class:`GridSDF`). A fine level stored in blocks
    (:class:`BlockSDF`) answers only where it holds nodes; its other points go to the next level.
    """

    def __init__(self, coarse: GridSDF, coarse_error_m: float,
                 fine: list[tuple[GridSDF, float]] | None = None) -> None:
        self.coarse, self.coarse_error_m = coarse, float(coarse_error_m)
        self.fine = []
        for g, e in fine or []:
            lo = g.origin.astype(np.float64)
            hi = lo + float(g.h) * (np.array(g.shape) - 1)
            self.fine.append((g, float(e), lo, hi))

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f_SDF (K,) float32, error bound (K,) float64) at ``points`` (K, 3)."""
        p = np.asarray(points).reshape(-1, 3)
        if not self.fine:
            return self.coarse(p), np.full(len(p), self.coarse_error_m)
        val = np.empty(len(p), dtype=np.float32)
        err = np.empty(len(p))
        todo = np.ones(len(p), dtype=bool)
        for g, e, lo, hi in self.fine:
            inside = todo & (p[:, 0] >= lo[0]) & (p[:, 0] <= hi[0]) & (p[:, 1] >= lo[1]) & (p[:, 1] <= hi[1]) \
                & (p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2])
            idx = np.flatnonzero(inside)
            if not len(idx):
                continue
            if isinstance(g, BlockSDF):  # only where it holds nodes; the rest goes to the next level
                v, known = g.lookup(p[idx])
                idx, v = idx[known], v[known]
            else:
                v = g(p[idx])
            val[idx] = v
            err[idx] = e
            todo[idx] = False
        rest = np.flatnonzero(todo)
        if len(rest) == len(p):
            return self.coarse(p), np.full(len(p), self.coarse_error_m)
        if len(rest):
            val[rest] = self.coarse(p[rest])
            err[rest] = self.coarse_error_m
        return val, err


def grid_nodes(origin: np.ndarray, spacing_m: float, shape: tuple[int, int, int], ix: slice) -> np.ndarray:
    """World positions (K,3) of the nodes in the x-slab ``ix`` (C order: x, y, z)."""
    xs = origin[0] + spacing_m * np.arange(shape[0])[ix]
    ys = origin[1] + spacing_m * np.arange(shape[1])
    zs = origin[2] + spacing_m * np.arange(shape[2])
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    return np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)


class ExactSDF:
    """Exact f_SDF with python-fcl distances, Open3D occupancy signs and analytic no-go."""

    def __init__(self, vertices: Sequence[np.ndarray], faces: Sequence[np.ndarray], watertight: Sequence[bool],
                 no_go: Sequence[dict], occupancy_rays: int = 3) -> None:
        self.fcl = FclDistance(vertices, faces)
        self.mesh = MeshSDF(vertices, faces, watertight, occupancy_rays)
        self.no_go = list(no_go)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] at ``points`` (K,3) → (K,) float64."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        d = self.fcl.point_distance(p)
        d = np.where(self.mesh.inside(p), -d, d)
        return np.minimum(d, nogo_signed_distance(p, self.no_go))


#: slack [m] on the bounding-box bound of :func:`exact_signed_distance`: covers the float32
#: rounding of Open3D's points, vertices and distances (~1e-7 relative) many times over
BOX_BOUND_SLACK_M = 1e-5


def box_distance(points: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Distance [m] from ``points`` (K,3) to the nearest of ``boxes`` (M,2,3) = (min, max)
    corners; 0 inside a box, +inf without boxes. A lower bound of the distance to anything
    inside the boxes."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    out = np.full(len(p), np.inf)
    for lo, hi in np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3):
        np.minimum(out, np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi)), axis=1), out=out)
    return out


def mesh_boxes(vertices: Sequence[np.ndarray]) -> np.ndarray:
    """Axis-aligned bounding boxes (M,2,3) of the meshes, from their float32 vertices (what
    Open3D queries)."""
    out = [np.stack([np.asarray(v, np.float32).min(axis=0), np.asarray(v, np.float32).max(axis=0)])
           for v in vertices if len(v)]
    return np.asarray(out, dtype=np.float64).reshape(-1, 2, 3)


def exact_signed_distance(points: np.ndarray, mesh: MeshSDF, no_go: Sequence[dict],
                          boxes: np.ndarray | None = None) -> np.ndarray:
    """Exact f_SDF (eq. 3) of meshes ∪ no-go regions at ``points`` (K,3) → (K,) float64.

    ``boxes`` (the meshes' :func:`mesh_boxes`): a point outside every box whose no-go
    distance is below its distance to the boxes (minus ``BOX_BOUND_SLACK_M``) takes the no-go
    value without a mesh query: the mesh distance there is at least the box distance and
    the point is inside no mesh, so the minimum is the no-go value, the same number the
    query would give (near the no-go planes, most of the planner's exact queries:
    docs/stages/motion.md).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    ng = nogo_signed_distance(p, no_go)
    if boxes is None or not len(p):
        return np.minimum(mesh.signed(p), ng)
    box = box_distance(p, boxes)
    query = np.flatnonzero(~((box > BOX_BOUND_SLACK_M) & (ng <= box - BOX_BOUND_SLACK_M)))
    out = ng.copy()
    if len(query):
        out[query] = np.minimum(mesh.signed(p[query]), ng[query])
    return out
