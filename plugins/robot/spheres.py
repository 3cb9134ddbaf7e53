"""Collision spheres P_R from URDF collision primitives (box, cylinder, sphere, mesh).

Each primitive is replaced by spheres whose union *contains* it (conservative: the
planner's sphere model is never smaller than the body the URDF declares, so clearance
certified on the spheres holds for the URDF body; ``tests/plugins/robot`` checks the
containment on sampled points of every primitive):
* box: a grid of ceil(size / cell_m) spheres per axis, each the circumscribed sphere of
  its cell (for a thin box, up to the cell's half-diagonal past its faces); or, with a
  tolerance t, the grid with the fewest cells whose spheres reach at most t beyond it
  (:func:`cover_box_tight`);
* cylinder (axis = local z): ceil(length / (2·radius)) spheres along the axis, each the
  circumscribed sphere of its slab (up to 41 % larger than the radius, and as far as the
  radius past an end cap); or, with a tolerance t (``robot/urdf.cover_tolerance_m``),
  a cover that reaches at most t beyond the cylinder anywhere (:func:`cover_cylinder_tight`:
  axis spheres in the core, ring layers at the caps);
* sphere: itself;
* mesh: the covering spheres of its axis-aligned bounding box in the link frame (within t
  of that box, with a tolerance).

The tool link is different (``front``): its contact face must stay free, so no sphere may
reach more than ``bulge_m`` beyond the primitives' front (the face side, +x of the tool
frame). A cylinder whose axis lies along that direction gets a *one-sided* cover
(:func:`cover_cylinder_one_sided`): rings of spheres centred behind its front face, each
bulging at most ``bulge_m`` past it; any other primitive on that link must already stay
within the limit, or the URDF is refused.
Centres are returned in the frame of the link that owns the ``<collision>`` element.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import InputError


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    vals = [float(v) for v in text.split()]
    if len(vals) != n:
        raise InputError(f"URDF attribute {text!r}: expected {n} numbers")
    return np.array(vals)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF fixed-axis rpy -> rotation matrix R_z(y) R_y(p) R_x(r)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def cover_box(size: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering an axis-aligned box of full ``size`` centred at the origin."""
    size = np.asarray(size, dtype=float)
    counts = np.maximum(1, np.ceil(size / cell_m - 1e-9)).astype(int)
    half = size / counts / 2.0
    axes = [(-size[i] / 2 + half[i] * (2 * np.arange(counts[i]) + 1)) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return g, np.full(len(g), float(np.linalg.norm(half)))


def box_cover_overshoot(half: np.ndarray) -> np.ndarray:
    """How far past a box the circumscribed spheres of its grid cells reach, for cells of
    half-extents ``half`` (..., 3): |h| − min(h), along the normal of the face across the
    cell's thinnest axis (in any other direction the sphere stays nearer the box)."""
    return np.linalg.norm(half, axis=-1) - np.min(half, axis=-1)


def cover_box_tight(size: np.ndarray, tol_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering an axis-aligned box of full ``size`` centred at the origin that reach
    at most ``tol_m`` beyond it: the grid (cells per axis) with the fewest cells whose
    circumscribed spheres stay within the tolerance (:func:`box_cover_overshoot`; ties: the
    smaller overshoot), found by trying every grid up to cells of half-extent t / 2."""
    size, t = np.asarray(size, dtype=float), float(tol_m)
    if not (np.all(size > 0) and t > 0):
        raise ValueError(f"cover_box_tight needs a size and a tolerance > 0, got {size.tolist()}, {t}")
    top = np.maximum(1, np.ceil(size / t - 1e-9)).astype(int) + 1  # cells of half-extent ≥ t/2 suffice
    n = np.stack(np.meshgrid(*(np.arange(1, k + 1) for k in top), indexing="ij"), axis=-1).reshape(-1, 3)
    over = box_cover_overshoot(size / (2 * n))
    ok = np.flatnonzero(over <= t + 1e-12)
    best = ok[np.lexsort((over[ok], np.prod(n[ok], axis=1)))[0]]
    counts = n[best]
    half = size / counts / 2.0
    axes = [(-size[i] / 2 + half[i] * (2 * np.arange(counts[i]) + 1)) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return g, np.full(len(g), float(np.linalg.norm(half)))


def cover_cylinder(radius: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a cylinder of axis z centred at the origin."""
    k = max(1, math.ceil(length / (2.0 * radius) - 1e-9))
    h = length / k / 2.0
    z = -length / 2 + h * (2 * np.arange(k) + 1)
    c = np.zeros((k, 3))
    c[:, 2] = z
    return c, np.full(k, math.hypot(radius, h))


def _fewest_circles(R: float, rho: float) -> int:
    """The fewest circles of radius ``rho`` on a ring that can reach radius ``R`` all round (≥ 3)."""
    return max(3, math.ceil(math.pi / math.asin(min(1.0, rho / R)) - 1e-9))


def _ring_radius(R: float, rho: float, m: int) -> float | None:
    """Radius a of a ring of m circles of radius ``rho`` whose points midway between two
    neighbouring centres (angular offset π/m) lie at radius ``R`` (r² + a² − 2ra·cos(π/m) = ρ²,
    the smaller root, ≥ 0); None if m circles cannot reach R."""
    phi = math.pi / m
    disc = rho * rho - (R * math.sin(phi)) ** 2
    if disc < 0:
        return None
    return max(0.0, R * math.cos(phi) - math.sqrt(disc))


def _tight_rings(r: float, t: float, depth: float, max_h: float) -> list[tuple[float, int, float, float]]:
    """Rings (a, m, R, h) whose slab stacks cover the disk of radius ``r`` over ``depth`` from a
    cap: m spheres of radius R at radius a, in slabs of half-height h = R − t (so the sphere
    nearest the cap, centred h deep, reaches exactly t past it), each covering the circle of
    ρ = √(R² − h²) around its centre over its slab; a + R ≤ r + t keeps them within t radially.
    Rings go from the rim inward; each takes the (R, m) covering the most disk area per sphere."""
    rings: list[tuple[float, int, float, float]] = []
    rem = r
    while rem > 1e-12:
        best = None
        R_hi = min(r + t, max_h + t)
        for R in np.linspace(t * 1.05, R_hi, 48):
            h = R - t
            rho = math.sqrt(max(0.0, R * R - h * h))
            a_max = r + t - R
            if a_max < -1e-12 or h <= 0:
                continue
            layers = max(1, math.ceil(depth / (2 * h) - 1e-9))
            if rho >= rem:  # one sphere on the axis covers what is left
                cand = (rem * rem / layers, 0.0, 1, R, h, 0.0)
            else:
                cand = None
                for m in range(_fewest_circles(rem, rho), _fewest_circles(rem, rho) + 48):
                    phi = math.pi / m
                    a = _ring_radius(rem, rho, m)  # the smallest ring radius whose circles still reach rem
                    if a is None or a > a_max + 1e-12:
                        continue
                    d2 = rho * rho - (a * math.sin(phi)) ** 2
                    lo = max(0.0, a * math.cos(phi) - math.sqrt(max(0.0, d2)))
                    score = (rem * rem - lo * lo) / (m * layers)
                    if cand is None or score > cand[0]:
                        cand = (score, a, m, R, h, lo)
                if cand is None:
                    continue
            if best is None or cand[0] > best[0] + 1e-15:
                best = cand
        if best is None:
            raise ValueError(f"no sphere cover within {t} m of a disk of radius {r} m")
        _, a, m, R, h, lo = best
        rings.append((a, m, R, h))
        if lo >= rem - 1e-12:
            raise ValueError(f"sphere cover of a disk of radius {r} m within {t} m makes no progress")
        rem = lo
    return rings


def cover_cylinder_tight(radius: float, length: float, tol_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a cylinder of axis z centred at the origin that reach at most ``tol_m``
    beyond it anywhere (radially and past both end caps).

    Core: spheres on the axis of radius R_a = r + t (radial overshoot t), centred at least r
    deep from each cap (cap overshoot R_a − r ≤ t), each covering the full disk over
    ±h_a = ±√(R_a² − r²) of its centre, spaced ≤ 2·h_a. Caps: the zone closer than r − h_a to
    a cap (the whole cylinder when it is shorter than 2r) is covered ring by ring
    (:func:`_tight_rings`): each ring's spheres are stacked in slabs from the cap, the first
    reaching t past it (and, over the whole length, the last t past the other cap).
    """
    r, L, t = float(radius), float(length), float(tol_m)
    if not (r > 0 and L > 0 and t > 0):
        raise ValueError(f"cover_cylinder_tight needs radius, length, tolerance > 0, got {r}, {L}, {t}")
    Ra = r + t
    ha = math.sqrt(Ra * Ra - r * r)
    centres, radii = [], []
    if L >= 2 * r:
        lo, hi = -L / 2 + r, L / 2 - r  # axis-sphere centres, ≥ r deep
        k = max(1, math.ceil((hi - lo) / (2 * ha) - 1e-9)) + 1 if hi > lo else 1
        z = np.linspace(lo, hi, k) if k > 1 else np.array([0.5 * (lo + hi)])
        centres.append(np.c_[np.zeros((len(z), 2)), z])
        radii.append(np.full(len(z), Ra))
        zones = [(1.0, r - ha, L), (-1.0, r - ha, L)]  # (which cap, depth to cover, length)
    else:
        zones = [(1.0, L, L)]  # the whole length, stacked from the +z cap down to the −z cap
    for sign, depth, length_ in zones:
        if depth <= 1e-12:
            continue
        for a, m, R, h in _tight_rings(r, t, depth, min(length_ / 2, max(depth, t))):
            layers = max(1, math.ceil(depth / (2 * h) - 1e-9))
            ang = 2 * math.pi * np.arange(m) / m
            ring = np.c_[a * np.cos(ang), a * np.sin(ang)] if a > 0 else np.zeros((1, 2))
            for j in range(layers):
                d = min(h + 2 * h * j, L - h)  # slab centre depth; the last slab ends at the far cap at most
                centres.append(np.c_[ring, np.full(len(ring), sign * (L / 2 - d))])
                radii.append(np.full(len(ring), R))
    return np.concatenate(centres), np.concatenate(radii)


def ring_cover(radius: float, rho: float) -> np.ndarray:
    """Centres (K, 2) of circles of radius ``rho`` whose union covers the disk of ``radius``.

    Rings from the rim inward. A ring of m centres at radius a covers the whole annulus
    [r_lo, r_hi] where the point midway between two neighbouring centres (angular offset
    π/m, the farthest from both) is within ρ: r² + a² − 2ra·cos(π/m) ≤ ρ². With r_hi set to
    the radius still to cover, a = R cos φ − √(ρ² − R² sin² φ) and r_lo = 2a cos φ − R
    (φ = π/m); each ring takes the m that covers the most area per circle. A last circle at
    the centre covers r ≤ ρ. The covering is exact, not sampled.
    """
    if not (radius > 0 and rho > 0):
        raise ValueError(f"ring_cover needs radius > 0 and rho > 0, got {radius}, {rho}")
    out = []
    R = float(radius)
    while R > rho:
        best = None
        m_min = _fewest_circles(R, rho)
        for m in range(m_min, m_min + 64):
            phi = math.pi / m
            a = _ring_radius(R, rho, m)
            if a is None:
                continue
            r_lo = max(0.0, 2 * a * math.cos(phi) - R)
            score = (R * R - r_lo * r_lo) / m
            if best is None or score > best[0] + 1e-15:
                best = (score, m, a, r_lo)
        _, m, a, r_lo = best
        ang = 2 * math.pi * np.arange(m) / m + (math.pi / m if len(out) % 2 else 0.0)
        out.append(np.c_[a * np.cos(ang), a * np.sin(ang)])
        R = r_lo
    if R > 0:
        out.append(np.zeros((1, 2)))
    return np.concatenate(out)


def _one_sided_layers(circumradius: float, tiling: Any, length: float, bulge_m: float,
                      max_sphere_radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a prism of axis z (cross-section of ``circumradius``, covered by
    circles of radius ρ at ``tiling(ρ)`` → (K, 2)) centred at the origin, none reaching more
    than ``bulge_m`` beyond its +z face. See :func:`cover_cylinder_one_sided`."""
    if not (circumradius > 0 and length > 0 and bulge_m > 0 and max_sphere_radius_m > bulge_m):
        raise ValueError(f"one-sided cover needs sizes, length, bulge > 0 and max sphere radius > bulge; got "
                         f"{circumradius}, {length}, {bulge_m}, {max_sphere_radius_m}")
    b = float(bulge_m)
    R = (circumradius * circumradius + b * b) / (2 * b)  # one sphere per layer, reaching the rim at the front
    if R > max(max_sphere_radius_m, math.sqrt(2) * circumradius):  # no larger than the plain cover's spheres
        R = float(max_sphere_radius_m)
    c = R - b
    rho = math.sqrt(b * (2 * R - b))
    cross = tiling(rho) if rho < circumradius * (1 - 1e-12) else np.zeros((1, 2))
    layers = max(1, math.ceil(length / (2 * c) - 1e-9))
    # layer j covers depths d_j ± c; the first touches the front, the last the back face
    d = c + (length - 2 * c) * np.arange(layers) / (layers - 1) if layers > 1 else np.array([c])
    z = length / 2 - d
    centres = np.concatenate([np.c_[cross, np.full(len(cross), zk)] for zk in z])
    return centres, np.full(len(centres), R)


def cover_cylinder_one_sided(radius: float, length: float, bulge_m: float,
                             max_sphere_radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a cylinder of axis z centred at the origin, none reaching more
    than ``bulge_m`` beyond its +z face (the front).

    A sphere of radius R centred a depth c = R − b behind the front face (b = bulge_m)
    covers the front face within ρ = √(R² − c²) = √(b(2R − b)) of its axis, and, since
    its cross-section only grows going back to depth 2c, the whole column of radius ρ from
    depth 0 to 2c. So one layer is a :func:`ring_cover` of the cross-section with that ρ;
    further layers (spaced ≤ 2c) cover down to the back face. R is the radius whose ρ
    covers the cross-section with one sphere, unless that is larger than both
    ``max_sphere_radius_m`` and √2·radius (the plain cover's largest): then R is the cap
    and each layer a ring cover (a wide disk: many small spheres instead of one huge one).
    """
    return _one_sided_layers(radius, lambda rho: ring_cover(radius, rho), length, bulge_m, max_sphere_radius_m)


def cover_box_one_sided(size: np.ndarray, bulge_m: float, max_sphere_radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a box of full ``size`` centred at the origin, none reaching more
    than ``bulge_m`` beyond its +z face: as :func:`cover_cylinder_one_sided`, with the
    rectangle tiled by cells whose circumscribed circles have radius ≤ ρ."""
    a, b, L = (float(v) for v in size)

    def grid(rho: float) -> np.ndarray:
        cell = math.sqrt(2) * rho
        na, nb = max(1, math.ceil(a / cell - 1e-9)), max(1, math.ceil(b / cell - 1e-9))
        while math.hypot(a / na, b / nb) / 2 > rho * (1 + 1e-12):
            na, nb = (na + 1, nb) if a / na >= b / nb else (na, nb + 1)
        xs = -a / 2 + a / na * (np.arange(na) + 0.5)
        ys = -b / 2 + b / nb * (np.arange(nb) + 0.5)
        return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)

    return _one_sided_layers(math.hypot(a, b) / 2, grid, L, bulge_m, max_sphere_radius_m)


def _mesh_bounds(el: ET.Element, urdf_dir: Path | None, link: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    fname = el.get("filename", "")
    if fname.startswith("package://"):
        raise InputError(f"link {link!r}: collision mesh {fname!r} uses a package:// URI, which cannot be "
                         f"resolved here; give a path relative to the URDF file or list spheres explicitly")
    path = Path(fname.removeprefix("file://"))
    if not path.is_absolute():
        if urdf_dir is None:
            raise InputError(f"link {link!r}: collision mesh {fname!r} is relative, but the URDF has no folder")
        path = urdf_dir / path
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"link {link!r}: collision mesh {str(path)!r} is unreadable: {exc}") from None
    if mesh.vertices.shape[0] == 0:
        raise InputError(f"link {link!r}: collision mesh {str(path)!r} is empty")
    scale = _floats(el.get("scale"), 3, 1.0)
    v = np.asarray(mesh.vertices) * scale
    return v.min(axis=0), v.max(axis=0)


@dataclass(frozen=True)
class Primitive:
    """One URDF ``<collision>`` primitive in its link's frame: points x = R·x_local + xyz.

    ``kind`` "box" (``dims`` = size (3,)), "cylinder" (radius, length; axis = local z),
    "sphere" (radius,) or "mesh" (the bounding box lo (3,), hi (3,) of its vertices).
    """

    link: str
    kind: str
    dims: tuple[float, ...]
    R: np.ndarray
    xyz: np.ndarray

    def front(self, u: np.ndarray) -> float:
        """max over the primitive of u·x (u a unit vector in the link frame) [m]."""
        v = self.R.T @ u  # u in primitive coordinates
        if self.kind == "box":
            return float(self.xyz @ u + 0.5 * np.abs(v) @ np.asarray(self.dims))
        if self.kind == "cylinder":
            r, L = self.dims
            return float(self.xyz @ u + 0.5 * L * abs(v[2]) + r * math.sqrt(max(0.0, 1 - v[2] ** 2)))
        if self.kind == "sphere":
            return float(self.xyz @ u + self.dims[0])
        lo, hi = np.asarray(self.dims[:3]), np.asarray(self.dims[3:])
        return float(self.xyz @ u + v @ (lo + hi) / 2 + 0.5 * np.abs(v) @ (hi - lo))


@dataclass(frozen=True)
class FrontLimit:
    """The tool link's rule: its spheres reach at most ``bulge_m`` beyond the front of its
    collision primitives along ``axis`` (link frame; the tool frame's +x, toward the
    surface), so the contact face in front of them stays out of P_R."""

    link: str
    bulge_m: float
    max_sphere_radius_m: float
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)


def collision_primitives(urdf: str, urdf_dir: Path | None = None,
                         exclude_links: tuple[str, ...] = ()) -> list[Primitive]:
    """Every ``<collision>`` primitive of the URDF (InputError on malformed or unsupported ones)."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise InputError(f"URDF is not valid XML: {exc}") from None
    out = []
    for link in root.findall("link"):
        name = link.get("name", "")
        if name in exclude_links:
            continue
        for col in link.findall("collision"):
            org = col.find("origin")
            xyz = _floats(org.get("xyz") if org is not None else None, 3)
            R = rpy_to_matrix(_floats(org.get("rpy") if org is not None else None, 3))
            geom = col.find("geometry")
            if geom is None or len(geom) == 0:
                raise InputError(f"link {name!r}: a <collision> element has no geometry")
            g = geom[0]
            if g.tag == "box":
                dims = tuple(_floats(g.get("size"), 3))
            elif g.tag == "cylinder":
                dims = (float(g.get("radius", "0")), float(g.get("length", "0")))
            elif g.tag == "sphere":
                dims = (float(g.get("radius", "0")),)
            elif g.tag == "mesh":
                lo, hi = _mesh_bounds(g, urdf_dir, name)
                dims = tuple(lo) + tuple(hi)
            else:
                raise InputError(f"link {name!r}: unsupported collision geometry <{g.tag}>")
            if g.tag != "mesh" and not all(np.isfinite(d) and d > 0 for d in dims):
                raise InputError(f"link {name!r}: <{g.tag}> needs positive finite dimensions, got {list(dims)}")
            out.append(Primitive(name, g.tag, tuple(float(d) for d in dims), R, xyz))
    return out


def cover_primitive(p: Primitive, cell_m: float, tol_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Covering spheres (centres (K,3) in the link frame, radii (K,)) of one primitive; with
    ``tol_m``, none reaching more than that beyond it (:func:`cover_cylinder_tight`,
    :func:`cover_box_tight`), else one sphere per slab of a cylinder and per ``cell_m`` cell
    of a box."""
    def box(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return cover_box_tight(size, tol_m) if tol_m else cover_box(size, cell_m)

    if p.kind == "box":
        c, r = box(np.asarray(p.dims))
    elif p.kind == "cylinder":
        c, r = cover_cylinder_tight(*p.dims, tol_m) if tol_m else cover_cylinder(*p.dims)
    elif p.kind == "sphere":
        c, r = np.zeros((1, 3)), np.array([p.dims[0]])
    else:
        lo, hi = np.asarray(p.dims[:3]), np.asarray(p.dims[3:])
        c, r = box(hi - lo)
        c = c + (lo + hi) / 2
    return c @ p.R.T + p.xyz, r


def _cover_front_link(prims: list[Primitive], limit: FrontLimit, cell_m: float,
                      tol_m: float | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Spheres of the tool link's primitives under ``limit`` (see the module doc)."""
    u = np.asarray(limit.axis, float)
    u = u / np.linalg.norm(u)
    top = max(p.front(u) for p in prims) + limit.bulge_m
    centres, radii = [], []
    for p in prims:
        v = p.R.T @ u  # u in primitive coordinates
        axis = int(np.argmax(np.abs(v)))
        aligned = abs(abs(float(v[axis])) - 1.0) < 1e-9
        if p.kind == "cylinder" and aligned and axis == 2:
            c, r = cover_cylinder_one_sided(p.dims[0], p.dims[1], top - p.front(u), limit.max_sphere_radius_m)
        elif p.kind == "box" and aligned:
            perm = [k for k in range(3) if k != axis] + [axis]  # the front axis last
            c, r = cover_box_one_sided(np.asarray(p.dims)[perm], top - p.front(u), limit.max_sphere_radius_m)
            c = c[:, np.argsort(perm)]
        else:
            c, r = None, None
        if c is not None:
            if v[axis] < 0:  # the front is the primitive's −axis face
                c[:, axis] = -c[:, axis]
            c = c @ p.R.T + p.xyz
        else:
            c, r = cover_primitive(p, cell_m, tol_m)
        over = float(np.max(c @ u + r) - top)
        if over > 1e-9:
            raise InputError(f"link {limit.link!r}: the sphere cover of its <{p.kind}> collision primitive reaches "
                             f"{1000 * over:.1f} mm past the tool's contact-face limit (front of its collision "
                             f"geometry + {1000 * limit.bulge_m:.1f} mm along tool x); use cylinders along tool x "
                             f"(covered one-sided) or spheres for the tool body")
        centres.append(c)
        radii.append(r)
    return centres, radii


def spheres_from_urdf(urdf: str, cell_m: float, exclude_links: tuple[str, ...] = (),
                      urdf_dir: Path | None = None, front: FrontLimit | None = None,
                      tol_m: float | None = None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(frame names (S,), centres (S,3) in those frames, radii (S,)) covering all collision
    geometry; the primitives of ``front.link`` are covered under its contact-face rule;
    within ``tol_m`` of every primitive (None: one sphere per cylinder slab and box cell)."""
    prims = collision_primitives(urdf, urdf_dir, exclude_links)
    frames: list[str] = []
    centres: list[np.ndarray] = []
    radii: list[np.ndarray] = []
    links = list(dict.fromkeys(p.link for p in prims))
    for link in links:
        own = [p for p in prims if p.link == link]
        if front is not None and link == front.link:
            cs, rs = _cover_front_link(own, front, cell_m, tol_m)
        else:
            cs, rs = zip(*(cover_primitive(p, cell_m, tol_m) for p in own))
        for c, r in zip(cs, rs):
            centres.append(c)
            radii.append(r)
            frames += [link] * len(r)
    if not frames:
        return [], np.zeros((0, 3)), np.zeros(0)
    return frames, np.concatenate(centres), np.concatenate(radii)
