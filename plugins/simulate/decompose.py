"""Convex pieces of scene meshes for a physics engine that collides convex shapes only.

MuJoCo collides a mesh geom as its convex hull. The hub and the rudder are close to convex;
a blade is not (it is twisted and cambered), and its hull would fill the space between the
blade's faces and the water the robot moves through. So each mesh is cut into pieces by a
regular grid of ``cell_m`` cubes (a face goes to the cell of its centroid) and each piece is
collided as the hull of its faces' vertices. The hull of a patch of a surface with curvature
radius R and extent s lies at most ≈ s²/(8R) off the surface (0.6 mm for s = 3 cm and
R = 0.2 m), on its concave side only; a mesh whose hull is within ``convex_tol`` of its own
volume stays one piece. CoACD (approximate convex decomposition) would give fewer pieces but
takes ~1 min per blade, which a per-run stage cannot afford.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.plugins.collision.geometry import is_watertight


@dataclass
class ConvexPiece:
    """A convex hull of part of a mesh: vertices (V, 3) [m], triangles (F, 3), and the
    mesh's faces it was built from (``source`` (S,) indices into the mesh's faces)."""

    vertices: np.ndarray
    faces: np.ndarray
    source: np.ndarray | None = None


def _hull(points: np.ndarray, normal: np.ndarray, thicken_m: float) -> ConvexPiece | None:
    """The convex hull of ``points``; a flat patch is thickened by ± ``thicken_m`` along
    ``normal`` first (a hull needs volume)."""
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(np.round(points, 9), axis=0)
    if len(pts) < 3:
        return None
    for attempt in range(2):
        try:
            h = ConvexHull(pts)
            if h.volume > 1e-12:
                return ConvexPiece(pts[h.vertices].copy(), _reindex(h.simplices, h.vertices))
        except QhullError:
            pass
        if attempt == 0:
            n = normal / (np.linalg.norm(normal) or 1.0)
            pts = np.concatenate([pts + thicken_m * n, pts - thicken_m * n])
    return None


def _reindex(simplices: np.ndarray, used: np.ndarray) -> np.ndarray:
    remap = np.full(int(simplices.max()) + 1, -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return remap[simplices].astype(np.int64)


def mesh_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed volume enclosed by a triangle mesh (divergence theorem) [m³]; ~0 for an open sheet."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def convex_pieces(V: np.ndarray, F: np.ndarray, cell_m: float, convex_tol: float = 0.02,
                  thicken_m: float = 5e-4) -> list[ConvexPiece]:
    """Cut a triangle mesh into convex pieces (module doc): one hull if the mesh is closed and
    nearly convex, else the hulls of its faces grouped by ``cell_m`` grid cells [m]."""
    V = np.asarray(V, float)
    F = np.asarray(F, np.int64)
    if len(F) == 0:
        return []
    whole = _hull(V[np.unique(F)], np.array([0.0, 0.0, 1.0]), thicken_m) if is_watertight(V, F) else None
    vol = abs(mesh_volume(V, F))
    if whole is not None and vol > 0:
        hull_vol = abs(mesh_volume(whole.vertices, _outward(whole)))
        if hull_vol <= (1.0 + convex_tol) * vol:
            whole.source = np.arange(len(F))
            return [whole]
    cen = V[F].mean(axis=1)
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    cell = np.floor((cen - cen.min(axis=0)) / float(cell_m)).astype(np.int64)
    _, group = np.unique(cell, axis=0, return_inverse=True)
    group = group.reshape(-1)
    order = np.argsort(group, kind="stable")
    bounds = np.flatnonzero(np.diff(group[order])) + 1
    pieces = []
    for faces in np.split(order, bounds):
        piece = _hull(V[F[faces]].reshape(-1, 3), fn[faces].sum(axis=0), thicken_m)
        if piece is not None:
            piece.source = faces
            pieces.append(piece)
    return pieces


def _outward(piece: ConvexPiece) -> np.ndarray:
    """The piece's triangles wound outward (Qhull's simplices are not oriented)."""
    V, F = piece.vertices, piece.faces.copy()
    c = V.mean(axis=0)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    flip = np.einsum("ij,ij->i", n, V[F[:, 0]] - c) < 0
    F[flip] = F[flip][:, [0, 2, 1]]
    return F
