"""Small analytic surfaces with a root curve, for tests and benchmarks of the samplers.

Each builder returns (vertices (V,3), faces (F,3), root vertex ids) with outward normals
following the right-hand rule of the face winding. ``synthetic_propeller`` stands in for
the B-series scene when it is not available: three thin, twisted two-sided blades.
"""
from __future__ import annotations

import numpy as np

from propcover.plugins.scene.artifacts import SurfaceSet

Mesh = tuple[np.ndarray, np.ndarray, np.ndarray]


def grid_faces(nu: int, nv: int, wrap_v: bool = False) -> np.ndarray:
    """Triangles of an nu × nv vertex grid (index u·nv + v); ``wrap_v`` closes the v direction."""
    idx = np.arange(nu * nv).reshape(nu, nv)
    vv = nv if wrap_v else nv - 1
    i, j = np.meshgrid(np.arange(nu - 1), np.arange(vv), indexing="ij")
    i, j = i.ravel(), j.ravel()
    j1 = (j + 1) % nv
    a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j1], idx[i, j1]
    return np.concatenate([np.c_[a, b, c], np.c_[a, c, d]]).astype(np.int64)


def rectangle(length: float = 1.0, width: float = 0.5, n: int = 20) -> Mesh:
    """Flat rectangle in z = 0, x ∈ [0, length], y ∈ [0, width]; root = the edge x = 0.

    Exact geodesic distance from the root: φ = x. Normal +z.
    """
    nu, nv = n + 1, max(2, int(round(n * width / length)) + 1)
    x, y = np.meshgrid(np.linspace(0, length, nu), np.linspace(0, width, nv), indexing="ij")
    V = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)]
    return V, grid_faces(nu, nv), np.arange(nv, dtype=np.int64)


def annular_sector(r0: float = 0.1, r1: float = 0.5, angle: float = 1.2, n: int = 24) -> Mesh:
    """Flat annular sector in z = 0; root = the inner arc r = r0. Exact φ = r − r0."""
    nu = n + 1
    nv = max(3, int(round(n * r1 * angle / (r1 - r0))) + 1)
    r, t = np.meshgrid(np.linspace(r0, r1, nu), np.linspace(-angle / 2, angle / 2, nv), indexing="ij")
    V = np.c_[(r * np.cos(t)).ravel(), (r * np.sin(t)).ravel(), np.zeros(r.size)]
    return V, grid_faces(nu, nv), np.arange(nv, dtype=np.int64)


def cylinder_patch(radius: float = 0.3, angle: float = 2.0, height: float = 0.4, n: int = 30) -> Mesh:
    """Outside of a cylinder patch, θ ∈ [0, angle], z ∈ [0, height]; root = the line θ = 0.

    Exact geodesic distance from the root: φ = radius·θ. Normal points away from the axis.
    """
    nu = n + 1
    nv = max(2, int(round(n * height / (radius * angle)))) + 1
    t, z = np.meshgrid(np.linspace(0, angle, nu), np.linspace(0, height, nv), indexing="ij")
    V = np.c_[(radius * np.cos(t)).ravel(), (radius * np.sin(t)).ravel(), z.ravel()]
    return V, grid_faces(nu, nv), np.arange(nv, dtype=np.int64)


def twisted_strip(length: float = 0.6, width: float = 0.25, twist: float = 1.0, n: int = 30) -> Mesh:
    """A strip along x, twisted by ``twist`` rad from root (x = 0) to tip; root = edge x = 0."""
    nu, nv = n + 1, max(2, int(round(n * width / length))) + 1
    x, s = np.meshgrid(np.linspace(0, length, nu), np.linspace(-width / 2, width / 2, nv), indexing="ij")
    a = twist * x / length
    V = np.c_[x.ravel(), (s * np.cos(a)).ravel(), (s * np.sin(a)).ravel()]
    return V, grid_faces(nu, nv), np.arange(nv, dtype=np.int64)


def thin_blade(r_root: float = 0.08, r_tip: float = 0.4, chord: float = 0.25, thickness: float = 0.02,
               twist: float = 0.6, n_span: int = 24, n_around: int = 48) -> Mesh:
    """A two-sided blade: a flat elliptic tube along +x (span), closed at the tip by a
    point, both faces one surface; root = the loop at x = r_root. Thin like a propeller blade."""
    xs = np.linspace(r_root, r_tip, n_span + 1)
    taper = np.sqrt(np.clip(1.0 - ((xs - r_root) / (r_tip - r_root)) ** 2, 0.0, 1.0)) * 0.8 + 0.2
    th = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    rows = []
    for x, k in zip(xs, taper):
        a = twist * (x - r_root) / (r_tip - r_root)
        c, t = 0.5 * chord * k * np.cos(th), 0.5 * thickness * k * np.sin(th)
        rows.append(np.c_[np.full_like(th, x), c * np.cos(a) - t * np.sin(a), c * np.sin(a) + t * np.cos(a)])
    V = np.concatenate(rows)
    F = grid_faces(len(xs), n_around, wrap_v=True)
    tip = len(V)
    V = np.vstack([V, [[r_tip + 0.01, 0.0, 0.0]]])
    last = (len(xs) - 1) * n_around + np.arange(n_around)
    cap = np.c_[last, np.roll(last, -1), np.full(n_around, tip)]
    F = np.concatenate([F, cap])[:, [0, 2, 1]]  # grid winding points inward here: flip to outward
    return V, F.astype(np.int64), np.arange(n_around, dtype=np.int64)


def rotate_z(V: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return V @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]).T


def surface_set(named: dict[str, Mesh]) -> SurfaceSet:
    """A SurfaceSet from {name: (V, F, root)}."""
    return SurfaceSet(
        names=list(named),
        vertices=[np.asarray(m[0], np.float64) for m in named.values()],
        faces=[np.asarray(m[1], np.int64) for m in named.values()],
        root_vertices=[np.asarray(m[2], np.int64) for m in named.values()],
    )


def synthetic_propeller(n_blades: int = 3, **blade: float) -> SurfaceSet:
    """``n_blades`` thin blades about the z axis, 2π/n apart (stand-in for the B-series scene)."""
    V, F, root = thin_blade(**blade)
    return surface_set({f"blade{i}": (rotate_z(V, 2 * np.pi * i / n_blades), F, root) for i in range(n_blades)})
