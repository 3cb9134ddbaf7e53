"""Connectivity ``ball_pivoting``: E_c from a Ball Pivoting reconstruction (paper III-A b).

Per surface (so that no edge can join two surfaces): Open3D's BPA with ball radii
``radius_factors``·h over the points and their normals; E_c = the edges of the resulting
triangles, minus any longer than ``max_edge_factor``·h. BPA can leave a surface in pieces
(holes at sharp curvature; single points at thin blade edges, where the two faces are
closer than the ball): points of pieces of at most ``patch_max_points`` points get fan
edges to their ``patch_neighbours`` nearest same-side points, then with
``bridge_components`` the remaining pieces of one surface are joined by their shortest
point pair, both within ``bridge_factor``·h and reported. Isolated points are reported too.

Rim edges (``max_normal_angle_deg``, ours): BPA also joins the two faces of a blade around
its thin leading and trailing edges and tip, where neighbouring normals turn by ~180°. No
surface-constrained motion of a flat disk tool follows such an edge (f_lin / f_S interpolate
the normal through the rim, eq. 4b), so an E_c edge whose normals differ by more than
``max_normal_angle_deg`` is dropped, and fans and bridges stay within the same limit: each
face is then its own piece of G_c, and N_conn counts the pieces a tool can actually cover
without lifting off. 180 keeps every BPA edge (the paper's E_c).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.connectivity.components import components
from propcover.plugins.sampler.artifacts import Samples


@dataclass
class BallPivotingParams:
    radius_factors: list[float] = param(
        [0.75, 1.0, 1.5], help="BPA ball radii as multiples of the sample spacing h (ascending)")
    max_edge_factor: float = param(2.0, gt=0.0, help="drop reconstructed edges longer than this × h")
    patch_max_points: int = param(
        3, ge=0, help="pieces of at most this many points get fan edges to their nearest same-side points")
    patch_neighbours: int = param(3, ge=1, help="fan edges per point of such a piece")
    bridge_components: bool = param(True, help="join the remaining pieces of one surface by their closest pair")
    bridge_factor: float = param(2.0, gt=0.0, help="longest patch/bridge edge, × h; farther pieces stay apart")
    max_normal_angle_deg: float = param(60.0, gt=0.0, le=180.0,
                                        help="drop E_c edges whose point normals differ by more than this (around "
                                             "a blade's rim) [deg]; 180 = keep all (the paper)")

    def validate(self, where: str) -> None:
        if not self.radius_factors or any(not r > 0 for r in self.radius_factors):
            raise ConfigError(f"{where}.radius_factors = {self.radius_factors!r}: need a non-empty list of values > 0")
        if list(self.radius_factors) != sorted(self.radius_factors):
            raise ConfigError(f"{where}.radius_factors = {self.radius_factors!r} must be ascending")


def bpa_triangles(points: np.ndarray, normals: np.ndarray, radii: list[float]) -> np.ndarray:
    """Triangles (T, 3) over the given points by Open3D ball pivoting (indices preserved)."""
    import open3d as o3d  # 0.7 s to import: only where it runs (a warm run never does)

    if len(points) < 3:
        return np.zeros((0, 3), np.int64)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.ascontiguousarray(points, np.float64)))
    pcd.normals = o3d.utility.Vector3dVector(np.ascontiguousarray(normals, np.float64))
    mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pcd, o3d.utility.DoubleVector(radii))
    tri = np.asarray(mesh.triangles, dtype=np.int64).reshape(-1, 3)
    if len(mesh.vertices) != len(points) or not np.allclose(np.asarray(mesh.vertices), points):
        raise RuntimeError("Open3D ball pivoting reordered the vertices; cannot map triangles to sample ids")
    return tri


def triangle_edges(tri: np.ndarray) -> np.ndarray:
    """Sorted unique undirected edges (i < j) of triangles."""
    if len(tri) == 0:
        return np.zeros((0, 2), np.int64)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def patch_small_pieces(points: np.ndarray, normals: np.ndarray, edges: np.ndarray, max_len: float,
                       max_piece: int, k: int) -> np.ndarray:
    """Edges from every point of a piece of at most ``max_piece`` points to its ``k`` nearest
    same-side points (n_i·n_j > 0.5) outside the piece, within ``max_len``.

    BPA leaves single points unconnected where the two faces of a thin blade edge are
    closer than the ball (the ball cannot rest on one face there); this fan restores the
    triangle-like neighbourhood such a point would have had.
    """
    n = len(points)
    comp = components(n, edges)
    size = np.bincount(comp)
    small = np.flatnonzero(size[comp] <= max_piece)
    if len(small) == 0 or len(small) == n:
        return np.zeros((0, 2), np.int64)
    tree = cKDTree(points)
    kk = min(n, k + max_piece + 8)
    dist, nb = tree.query(points[small], kk, distance_upper_bound=max_len)
    out = []
    for row, i in enumerate(small):
        ok = (np.isfinite(dist[row])) & (nb[row] < n)
        cand = nb[row][ok]
        cand = cand[(comp[cand] != comp[i]) & ((normals[cand] @ normals[i]) > 0.5)][:k]
        out += [(min(i, j), max(i, j)) for j in cand.tolist()]
    return np.unique(np.asarray(out, np.int64).reshape(-1, 2), axis=0)


def normal_ok(normals: np.ndarray, edges: np.ndarray, max_angle_deg: float) -> np.ndarray:
    """(E,) bool: the edge's endpoint normals differ by at most ``max_angle_deg``."""
    if len(edges) == 0 or max_angle_deg >= 180.0:
        return np.ones(len(edges), dtype=bool)
    cos = (normals[edges[:, 0]] * normals[edges[:, 1]]).sum(axis=1)
    return cos >= np.cos(np.radians(max_angle_deg)) - 1e-12


def bridges(points: np.ndarray, normals: np.ndarray, edges: np.ndarray, max_len: float,
            max_angle_deg: float = 180.0) -> np.ndarray:
    """Edges joining the components of (points, edges): repeatedly link the component pair
    with the shortest point pair (≤ max_len, normals within ``max_angle_deg``, same-side
    pairs first), like Kruskal on components."""
    comp = components(len(points), edges)
    if comp.max(initial=0) == 0:
        return np.zeros((0, 2), np.int64)
    pairs = cKDTree(points).query_pairs(max_len, output_type="ndarray")
    pairs = pairs[comp[pairs[:, 0]] != comp[pairs[:, 1]]]
    pairs = pairs[normal_ok(normals, pairs, max_angle_deg)]
    if len(pairs) == 0:
        return np.zeros((0, 2), np.int64)
    d = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    other_side = (normals[pairs[:, 0]] * normals[pairs[:, 1]]).sum(1) <= 0.5
    order = np.lexsort((pairs[:, 1], pairs[:, 0], d, other_side))
    import networkx as nx

    uf = nx.utils.UnionFind(range(comp.max() + 1))
    out = []
    for i, j in pairs[order]:
        a, b = comp[i], comp[j]
        if uf[a] != uf[b]:
            uf.union(a, b)
            out.append((min(i, j), max(i, j)))
    return np.asarray(out, np.int64).reshape(-1, 2)


@register
class BallPivoting(Stage):
    family = "connectivity"
    name = "ball_pivoting"
    version = "1"
    description = "E_c from the edges of an Open3D ball-pivoting mesh, per surface (no cross-surface edges)"
    Params = BallPivotingParams
    inputs = {"samples": Samples}
    outputs = {"adjacency": Adjacency}

    def run(self, inputs, ctx):
        s: Samples = inputs["samples"]
        p = self.params
        h = s.spacing_m
        all_tri, all_edges = [], []
        for sid, name in enumerate(s.surface_names):
            ids = np.flatnonzero(s.surface_id == sid)
            P, N = s.points[ids], s.normals[ids]
            tri = bpa_triangles(P, N, [f * h for f in p.radius_factors])
            e = triangle_edges(tri)
            if len(e):
                e = e[np.linalg.norm(P[e[:, 0]] - P[e[:, 1]], axis=1) <= p.max_edge_factor * h]
                rim = ~normal_ok(N, e, p.max_normal_angle_deg)
                if rim.any():
                    ctx.note(f"{name}: dropped {int(rim.sum())} edge(s) around the rim (normals > "
                             f"{p.max_normal_angle_deg:g}° apart)")
                    e = e[~rim]
            if p.patch_max_points > 0 and len(ids) > 1:
                f = patch_small_pieces(P, N, e, p.bridge_factor * h, p.patch_max_points, p.patch_neighbours)
                if len(f):
                    ctx.note(f"{name}: ball pivoting left small pieces (≤ {p.patch_max_points} points); "
                             f"added {len(f)} fan edge(s) ≤ {p.bridge_factor:g}·h to nearest same-side points")
                    e = np.unique(np.concatenate([e, f]), axis=0)
            if p.bridge_components and len(ids) > 1:
                b = bridges(P, N, e, p.bridge_factor * h, p.max_normal_angle_deg)
                if len(b):
                    ctx.note(f"{name}: {len(b) + 1} pieces after ball pivoting; joined by {len(b)} bridge "
                             f"edge(s) ≤ {p.bridge_factor:g}·h")
                    e = np.concatenate([e, b])
            all_tri.append(ids[tri])
            all_edges.append(ids[e])
        edges = np.concatenate(all_edges) if all_edges else np.zeros((0, 2), np.int64)
        edges = np.unique(np.sort(edges, axis=1), axis=0).astype(np.int64).reshape(-1, 2)
        deg = np.bincount(edges.ravel(), minlength=len(s))
        isolated = np.flatnonzero(deg == 0).astype(np.int64)
        if len(isolated):
            ctx.note(f"{len(isolated)} isolated point(s) with no E_c edge: ids {isolated[:20].tolist()}"
                     + (" …" if len(isolated) > 20 else ""))
        ctx.note(f"{len(edges)} edges over {len(s)} points, {sum(len(t) for t in all_tri)} triangles")
        tri = np.concatenate(all_tri).astype(np.int64).reshape(-1, 3) if all_tri else np.zeros((0, 3), np.int64)
        return {"adjacency": Adjacency(edges=edges, isolated=isolated, triangles=tri,
                                       points=np.asarray(s.points, np.float64))}

    def log(self, outputs, rec, path):
        import rerun as rr

        a: Adjacency = outputs["adjacency"]
        if a.points is None or len(a.points) == 0:
            return
        if a.triangles is not None and len(a.triangles):
            rec.log(f"{path}/bpa_mesh", rr.Mesh3D(vertex_positions=a.points, triangle_indices=a.triangles,
                                                  albedo_factor=[0.55, 0.65, 0.8, 0.6]))
        if len(a.edges):
            rec.log(f"{path}/edges", rr.LineStrips3D(a.points[a.edges], colors=[40, 40, 40], radii=0.0008))
        if len(a.isolated):
            rec.log(f"{path}/isolated", rr.Points3D(a.points[a.isolated], colors=[255, 0, 0], radii=0.006))

    def export(self, outputs, folder: Path) -> list[Path]:
        return []
