"""Geometry of the generated scene: a Wageningen B-series propeller and a NACA 00xx rudder.

Pure numpy functions, no stage machinery (the stage is ``generated.py``). SI units.

Propeller frame (also the world frame of the generated scene)
    x  along the shaft axis, pointing aft (downstream, from the hull toward the rudder)
    z  up (the rudder stock is vertical);  y = z × x completes a right-handed frame
    origin at the centre of the hub's cylindrical part, on the axis
The propeller is right-handed: seen from astern (looking along −x) it turns clockwise,
i.e. about −x. Blade k of Z points along e(α_k) = (0, sin α_k, cos α_k), α_k = α_0 + k·360°/Z,
so with α_0 = 0 blade 0 points straight up (toward the rudder's upper half); for Z = 3
blades 1 and 2 point down to +y and −y.

Blade construction (per radius r, from the tables in ``../shared/spec/scene.md`` for Z = 3 and
Oosterveld & van Oossanen 1975, Table 1, for Z ≥ 4):
    chord c = K·D·EAR/Z; t_max = (A_r − Z·B_r)·D; leading edge at a/c·c ahead of the
    generator line (this carries the B-series skew); max thickness at b/c from the LE;
    pitch angle φ = atan(P / (2πr)); the generator line is raked aft: x_g = r·tan(rake).
Section (the simpler section allowed by the spec, documented here): a NACA a = 0.8 mean
line with max camber f = camber_to_thickness·t_max (0.5 ≈ the flat face of the outer
B-series sections) plus a symmetric NACA 4-digit thickness form with a closed trailing
edge, stretched chordwise so that its maximum sits at b/c and scaled to the table's t_max.
Thickness is added normal to the chord line, so the section's thickness normal to its
chord is exactly t_max. The section is laid out in the unwrapped cylinder plane
(s along the rotation, x along the axis), pitched by φ, then wrapped onto the cylinder
of radius r. Sections at all radii share the same chordwise stations, so the loft is a
structured grid of rings; the tip (K = 0 at r = R) closes in one vertex on the
generator line at r = R. Near the tip K is interpolated as g(x)·√(1 − x) (x = r/R) with
g piecewise-cubic through the table, which gives the rounded B-series tip and the exact
table values at the knots.

The blade obstacle mesh starts inside the hub (ring at 0.75·r_hub) and is capped there,
so each blade is a watertight solid that overlaps the hub; the cleanable surface is the
part from the hub cylinder r = r_hub outward, open at the root, whose boundary ring is
the root curve (blade ∩ hub).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from propcover.core.errors import ConfigError

Z_BLADES = 3  # the paper's propeller (Z = 3); the generator takes Z = 3 … 7 (Z_RANGE)
Z_RANGE = range(3, 8)  # blade counts of the B-series tables below
RUDDER_ANGLE_LIMIT_DEG = 30.0  # the rudder turns within ±30° (paper)

# Wageningen B-series radial tables (scene.md; Oosterveld & van Oossanen 1975, Table 1; Kuiper
# 1992): one for Z = 3, one for Z ≥ 4 (chord factor K = c·Z/(D·EAR), a/c and b/c differ; the
# thickness t/D = A_r − Z·B_r takes Z itself)
_RR = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
_K = np.array([1.633, 1.832, 2.000, 2.120, 2.186, 2.168, 2.127, 1.657, 0.0])  # c·Z/(D·EAR), Z = 3
_A_C = np.array([0.616, 0.611, 0.599, 0.583, 0.558, 0.526, 0.481, 0.400, 0.0])  # LE → generator line
_B_C = np.array([0.350, 0.350, 0.350, 0.355, 0.389, 0.442, 0.478, 0.500, 0.0])  # LE → t_max
_K4 = np.array([1.662, 1.882, 2.050, 2.152, 2.187, 2.144, 1.970, 1.582, 0.0])  # Z ≥ 4
_A_C4 = np.array([0.617, 0.613, 0.601, 0.586, 0.561, 0.524, 0.463, 0.351, 0.0])
_B_C4 = np.array([0.350, 0.350, 0.351, 0.355, 0.389, 0.443, 0.479, 0.500, 0.0])
_A_R = np.array([0.0526, 0.0464, 0.0402, 0.0340, 0.0278, 0.0216, 0.0154, 0.0092, 0.0030])
_B_R = np.array([0.0040, 0.0035, 0.0030, 0.0025, 0.0020, 0.0015, 0.0010, 0.0005, 0.0])

ROOT_EMBED = 0.75  # the blade solid starts at this fraction of the hub radius (inside the hub)


# ---------------------------------------------------------------------------------- tables
def check_blades(z: int) -> int:
    """``z`` if the B-series tables cover it (3 … 7 blades), else a ConfigError naming it."""
    if int(z) != z or int(z) not in Z_RANGE:
        raise ConfigError(f"n_blades = {z!r}: the B-series tables cover Z = {Z_RANGE.start} … {Z_RANGE.stop - 1}")
    return int(z)


def _g_knots(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g = K/√(1 − x) at the knots; g(1) continues the last table interval linearly."""
    g = k[:-1] / np.sqrt(1.0 - _RR[:-1])
    g_tip = g[-1] + (g[-1] - g[-2]) * (1.0 - _RR[-2]) / (_RR[-2] - _RR[-3])
    return _RR, np.append(g, g_tip)


class _Tables:
    """The interpolants of one table set (Z = 3, or Z ≥ 4)."""

    def __init__(self, k: np.ndarray, a_c: np.ndarray, b_c: np.ndarray) -> None:
        self.g = PchipInterpolator(*_g_knots(k), extrapolate=True)
        self.ac = PchipInterpolator(_RR[:-1], a_c[:-1], extrapolate=False)
        self.bc = PchipInterpolator(_RR[:-1], b_c[:-1], extrapolate=False)


_TABLES = {3: _Tables(_K, _A_C, _B_C), 4: _Tables(_K4, _A_C4, _B_C4)}


def _tables(z: int) -> _Tables:
    return _TABLES[3 if check_blades(z) == 3 else 4]


def k_factor(x: np.ndarray, z: int = Z_BLADES) -> np.ndarray:
    """K(r/R) = c·Z/(D·EAR): table values at the knots, elliptic (√) fall to 0 at the tip."""
    x = np.asarray(x, float)
    return _tables(z).g(x) * np.sqrt(np.clip(1.0 - x, 0.0, None))


def _clamped(interp: PchipInterpolator, x: np.ndarray) -> np.ndarray:
    return interp(np.clip(np.asarray(x, float), _RR[0], _RR[-2]))


def a_over_c(x: np.ndarray, z: int = Z_BLADES) -> np.ndarray:
    """Distance LE → generator line over chord (held at the end values outside 0.2–0.9)."""
    return _clamped(_tables(z).ac, x)


def b_over_c(x: np.ndarray, z: int = Z_BLADES) -> np.ndarray:
    """Distance LE → max thickness over chord (held at the end values outside 0.2–0.9)."""
    return _clamped(_tables(z).bc, x)


def t_over_d(x: np.ndarray, z: int = Z_BLADES) -> np.ndarray:
    """Max thickness over diameter, (A_r − Z·B_r); linear in r/R, extrapolated linearly."""
    t = _A_R - check_blades(z) * _B_R
    x = np.asarray(x, float)
    slope = (t[1] - t[0]) / (_RR[1] - _RR[0])
    return np.where(x < _RR[0], t[0] + slope * (x - _RR[0]), np.interp(x, _RR, t))


# -------------------------------------------------------------------------------- sections
def naca4_half_thickness(xi: np.ndarray) -> np.ndarray:
    """NACA 4-digit half thickness for t/c = 1 (closed trailing edge)."""
    xi = np.clip(xi, 0.0, 1.0)
    return 5.0 * (0.2969 * np.sqrt(xi) - 0.1260 * xi - 0.3516 * xi**2 + 0.2843 * xi**3 - 0.1036 * xi**4)


_XI = np.linspace(0.0, 1.0, 20001)
_H_MAX = float(naca4_half_thickness(_XI).max())  # 0.5000 at ξ ≈ 0.30


def thickness_form(u: np.ndarray, b: float) -> np.ndarray:
    """Half thickness over t_max at chord fraction u, with its maximum (0.5) at u = b."""
    xi = np.where(u <= b, 0.3 * u / b, 0.3 + 0.7 * (u - b) / (1.0 - b))
    return 0.5 * naca4_half_thickness(xi) / _H_MAX


def _xlogx(v: np.ndarray) -> np.ndarray:
    v = np.abs(v)
    return np.where(v > 0, v * np.log(np.where(v > 0, v, 1.0)), 0.0)


def a08_meanline(u: np.ndarray, a: float = 0.8) -> np.ndarray:
    """NACA a-series mean line (Abbott & von Doenhoff), normalised to a maximum of 1."""

    def sq_log(v: np.ndarray) -> np.ndarray:  # v²·ln|v| with the limit 0 at v = 0
        return np.abs(v) * _xlogx(v)

    def raw(x: np.ndarray) -> np.ndarray:
        g = -1.0 / (1.0 - a) * (a**2 * (0.5 * np.log(a) - 0.25) + 0.25)
        h = 1.0 / (1.0 - a) * (0.5 * (1.0 - a) ** 2 * np.log(1.0 - a) - 0.25 * (1.0 - a) ** 2) + g
        return (1.0 / (1.0 - a) * (0.5 * sq_log(a - x) - 0.5 * sq_log(1.0 - x)
                                   + 0.25 * (1.0 - x) ** 2 - 0.25 * (a - x) ** 2)
                - _xlogx(x) + g - h * x)

    peak = float(raw(np.linspace(0.0, 1.0, 4001)).max())
    return np.clip(raw(np.clip(u, 0.0, 1.0)) / peak, 0.0, None)


def chord_stations(n: int, cluster: float = 0.6) -> np.ndarray:
    """n chord fractions 0 … 1, a blend of cosine (edges refined) and uniform spacing."""
    s = np.linspace(0.0, 1.0, n)
    return cluster * 0.5 * (1.0 - np.cos(np.pi * s)) + (1.0 - cluster) * s


def radial_fractions(n_rings: int, cluster: float = 0.7) -> np.ndarray:
    """n_rings + 1 span fractions 0 … 1 (the last is the tip point), refined toward the tip."""
    t = np.linspace(0.0, 1.0, n_rings + 1)
    return cluster * np.sin(0.5 * np.pi * t) + (1.0 - cluster) * t


# ------------------------------------------------------------------------------- the blade
@dataclass(frozen=True)
class PropellerDesign:
    """The propeller's parameters (SI units; angles in radians)."""

    diameter_m: float = 0.8
    n_blades: int = Z_BLADES
    ear: float = 0.5
    pitch_ratio: float = 0.8
    hub_ratio: float = 0.18
    rake_rad: float = float(np.deg2rad(15.0))
    camber_to_thickness: float = 0.5
    hub_length_m: float = 0.26
    hub_cap_length_m: float = 0.08
    shaft_radius_m: float = 0.045
    shaft_length_m: float = 0.5
    blade0_angle_rad: float = 0.0
    radial_stations: int = 40
    chord_points: int = 48
    hub_segments: int = 96

    @property
    def radius_m(self) -> float:
        return 0.5 * self.diameter_m

    @property
    def hub_radius_m(self) -> float:
        return self.hub_ratio * self.radius_m

    def blade_angle(self, k: int) -> float:
        return self.blade0_angle_rad + 2.0 * np.pi * k / self.n_blades

    # section quantities at radius r [m]
    def chord(self, r: np.ndarray) -> np.ndarray:
        return k_factor(np.asarray(r) / self.radius_m, self.n_blades) * self.diameter_m * self.ear / self.n_blades

    def t_max(self, r: np.ndarray) -> np.ndarray:
        return t_over_d(np.asarray(r) / self.radius_m, self.n_blades) * self.diameter_m

    def pitch_angle(self, r: np.ndarray) -> np.ndarray:
        return np.arctan2(self.pitch_ratio * self.diameter_m, 2.0 * np.pi * np.asarray(r))


def section_unwrapped(des: PropellerDesign, r: float, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One closed section at radius r in the unwrapped cylinder plane, without axial shift.

    Returns (s, x) of the ring LE → suction side → TE → pressure side (2n − 2 points for
    n chord stations): s is the arc length along the rotation direction from the
    generator line, x the axial offset (aft positive) from the generator line.
    """
    c = float(des.chord(r))
    t = float(des.t_max(r))
    xr = r / des.radius_m
    a = float(a_over_c(xr, des.n_blades)) * c
    b = float(b_over_c(xr, des.n_blades))
    phi = float(des.pitch_angle(r))
    uc = u * c
    camber = des.camber_to_thickness * t * a08_meanline(u)
    half = t * thickness_form(u, b)
    v_back = camber + half  # suction side (faces forward, −x)
    v_face = camber - half  # pressure side (faces aft, +x)
    uu = np.concatenate([uc, uc[-2:0:-1]])
    vv = np.concatenate([v_back, v_face[-2:0:-1]])
    # chord direction LE → TE is (−cos φ, sin φ) in (s, x); the suction normal (−sin φ, −cos φ)
    s = (uu - a) * (-np.cos(phi)) + vv * (-np.sin(phi))
    x = (uu - a) * np.sin(phi) + vv * (-np.cos(phi))
    return s, x


def _wrap(r: float, s: np.ndarray, x: np.ndarray, alpha: float) -> np.ndarray:
    """Unwrapped (s, x) on the cylinder of radius r → 3-D points, blade direction α."""
    ang = alpha + s / r
    return np.stack([x, r * np.sin(ang), r * np.cos(ang)], axis=-1)


@dataclass
class BladeMesh:
    """A blade's lofted grid: the watertight solid and the index sets that make its surfaces."""

    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) outward oriented, watertight
    ring_ids: np.ndarray  # (n_rings, M) vertex id of ring j, point k (ring 0 inside the hub)
    tip_id: int
    face_ring: np.ndarray  # (F,) ring index j of the quad strip j → j+1 (−1: root cap)
    face_edge: np.ndarray  # (F,) ring edge k of the face (−1: root cap)
    n_chord: int  # chord stations per side (edges 0 … n−2 are suction, n−1 … 2n−3 pressure)


def blade_radii(des: PropellerDesign) -> np.ndarray:
    """Ring radii: one inside the hub, then r_hub … just below R; the tip point is at R."""
    r_hub, big_r = des.hub_radius_m, des.radius_m
    frac = radial_fractions(des.radial_stations)
    rings = r_hub + (big_r - r_hub) * frac[:-1]
    return np.concatenate([[ROOT_EMBED * r_hub], rings])


def axial_shift(des: PropellerDesign) -> float:
    """x offset that centres the blade root section (r = r_hub) on the hub (x = 0)."""
    u = chord_stations(des.chord_points)
    r = des.hub_radius_m
    _, x = section_unwrapped(des, r, u)
    x = x + r * np.tan(des.rake_rad)
    return -0.5 * float(x.min() + x.max())


def build_blade(des: PropellerDesign, k: int) -> BladeMesh:
    """Blade k as a watertight solid (root capped inside the hub, tip closed in a point)."""
    u = chord_stations(des.chord_points)
    n = len(u)
    m = 2 * n - 2
    radii = blade_radii(des)
    alpha = des.blade_angle(k)
    shift = axial_shift(des)
    rings = []
    for r in radii:
        s, x = section_unwrapped(des, float(r), u)
        rings.append(_wrap(float(r), s, x + r * np.tan(des.rake_rad) + shift, alpha))
    tip = _wrap(des.radius_m, np.zeros(1), np.array([des.radius_m * np.tan(des.rake_rad) + shift]), alpha)
    verts = np.concatenate(rings + [tip])
    nr = len(radii)
    ring_ids = np.arange(nr * m).reshape(nr, m)
    tip_id = nr * m
    faces, f_ring, f_edge = [], [], []
    kk = np.arange(m)
    k1 = (kk + 1) % m
    for j in range(nr - 1):
        a0, a1, b0, b1 = ring_ids[j, kk], ring_ids[j, k1], ring_ids[j + 1, kk], ring_ids[j + 1, k1]
        faces += [np.stack([a0, a1, b1], 1), np.stack([a0, b1, b0], 1)]
        f_ring += [np.full(m, j), np.full(m, j)]
        f_edge += [kk, kk]
    last = ring_ids[-1]
    faces.append(np.stack([last[kk], last[k1], np.full(m, tip_id)], 1))
    f_ring.append(np.full(m, nr - 1))
    f_edge.append(kk)
    # root cap: strips between suction point i and pressure point i (same chord station)
    root = ring_ids[0]
    up = root[:n]  # LE … TE on the suction side
    lo = np.concatenate([[root[0]], root[n:][::-1], [root[n - 1]]])  # LE … TE on the pressure side
    cap = [[up[0], up[1], lo[1]]]
    for i in range(1, n - 2):
        cap += [[up[i], up[i + 1], lo[i + 1]], [up[i], lo[i + 1], lo[i]]]
    cap.append([up[n - 2], up[n - 1], lo[n - 2]])
    cap = np.asarray(cap)[:, ::-1]  # traverse ring 0 against the strip next to it
    faces.append(cap)
    f_ring.append(np.full(len(cap), -1))
    f_edge.append(np.full(len(cap), -1))
    F = np.concatenate(faces).astype(np.int64)
    if signed_volume(verts, F) < 0:
        F = F[:, ::-1].copy()
    return BladeMesh(verts, F, ring_ids, tip_id, np.concatenate(f_ring), np.concatenate(f_edge), n)


def blade_surface(blade: BladeMesh, faces: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cleanable part of a blade (r ≥ r_hub): (V, F, root vertex ids).

    ``faces`` is "both", "pressure" (aft-facing face) or "suction" (forward-facing back).
    The root curve is ring 1 (the ring on the hub cylinder r = r_hub).
    """
    n = blade.n_chord
    keep = blade.face_ring >= 1
    if faces == "suction":
        keep &= blade.face_edge <= n - 2
    elif faces == "pressure":
        keep &= blade.face_edge >= n - 1
    elif faces != "both":
        raise ConfigError(f"faces = {faces!r} is not one of ['both', 'pressure', 'suction']")
    F = blade.faces[keep]
    used = np.unique(F)
    remap = np.full(len(blade.vertices), -1, np.int64)
    remap[used] = np.arange(len(used))
    root = np.intersect1d(blade.ring_ids[1], used)
    return blade.vertices[used].copy(), remap[F], remap[root]


# --------------------------------------------------------------------------- hub and shaft
def revolve(profile: np.ndarray, n_seg: int) -> tuple[np.ndarray, np.ndarray]:
    """Solid of revolution about x from a profile (x, r) whose first and last r are 0."""
    assert profile[0, 1] == 0.0 and profile[-1, 1] == 0.0
    th = 2.0 * np.pi * np.arange(n_seg) / n_seg
    mid = profile[1:-1]
    rings = np.stack([np.repeat(mid[:, 0], n_seg), (mid[:, 1:2] * np.sin(th)).ravel(),
                      (mid[:, 1:2] * np.cos(th)).ravel()], 1)
    p0 = np.array([[profile[0, 0], 0.0, 0.0]])
    p1 = np.array([[profile[-1, 0], 0.0, 0.0]])
    V = np.concatenate([p0, rings, p1])
    nr = len(mid)
    ids = 1 + np.arange(nr * n_seg).reshape(nr, n_seg)
    j = np.arange(n_seg)
    j1 = (j + 1) % n_seg
    F = [np.stack([np.zeros(n_seg, np.int64), ids[0, j1], ids[0, j]], 1)]
    for i in range(nr - 1):
        F += [np.stack([ids[i, j], ids[i, j1], ids[i + 1, j1]], 1), np.stack([ids[i, j], ids[i + 1, j1], ids[i + 1, j]], 1)]
    last = len(V) - 1
    F.append(np.stack([ids[-1, j], ids[-1, j1], np.full(n_seg, last)], 1))
    F = np.concatenate(F).astype(np.int64)
    if signed_volume(V, F) < 0:
        F = F[:, ::-1].copy()
    return V, F


def hub_profile(des: PropellerDesign, n_cap: int = 12) -> np.ndarray:
    """(x, r) profile: shaft (forward) → hub cylinder → elliptic boss cap (aft)."""
    half = 0.5 * des.hub_length_m
    r_h, r_s = des.hub_radius_m, des.shaft_radius_m
    x0 = -half - des.shaft_length_m
    beta = np.linspace(0.0, 0.5 * np.pi, n_cap + 1)[1:]
    cap = np.stack([half + des.hub_cap_length_m * np.sin(beta), r_h * np.cos(beta)], 1)
    cap[-1, 1] = 0.0
    body = np.array([[x0, 0.0], [x0, r_s], [-half, r_s], [-half, r_h], [half, r_h]])
    return np.concatenate([body, cap])


def build_hub(des: PropellerDesign) -> tuple[np.ndarray, np.ndarray]:
    """The hub with its boss cap and the shaft, one watertight solid of revolution."""
    return revolve(hub_profile(des), des.hub_segments)


# ----------------------------------------------------------------------------------- checks
def check_design(des: PropellerDesign) -> None:
    """Cross-checks that need the geometry: the blade root fits the hub, blades do not overlap."""
    check_blades(des.n_blades)
    u = chord_stations(des.chord_points)
    shift = axial_shift(des)
    half = 0.5 * des.hub_length_m
    if des.shaft_radius_m >= des.hub_radius_m:
        raise ConfigError(f"shaft_radius_m = {des.shaft_radius_m} must be below the hub radius "
                          f"{des.hub_radius_m:.4f} m (hub_ratio·D/2)")
    for r in (ROOT_EMBED * des.hub_radius_m, des.hub_radius_m):
        s, x = section_unwrapped(des, r, u)
        x = x + r * np.tan(des.rake_rad) + shift
        need = 2.0 * max(-x.min(), x.max())
        if need > des.hub_length_m:
            raise ConfigError(f"hub_length_m = {des.hub_length_m} is too short for the blade root "
                              f"(the root section spans {need:.3f} m along the axis)")
        span_deg = np.rad2deg((s.max() - s.min()) / r)
        if span_deg >= 360.0 / des.n_blades:
            raise ConfigError(f"the blade roots overlap on the hub (each spans {span_deg:.0f}° of "
                              f"{360 / des.n_blades:.0f}° for {des.n_blades} blades): lower ear = {des.ear} "
                              f"or raise hub_ratio = {des.hub_ratio}")


# ----------------------------------------------------------------------------------- rudder
def naca00_section(chord_m: float, thickness_ratio: float, n: int) -> np.ndarray:
    """Closed NACA 00xx section, LE at (0, 0), chord along +x: 2n − 2 points LE → upper → TE → lower."""
    u = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, n)))
    y = thickness_ratio * chord_m * naca4_half_thickness(u)
    y[-1] = 0.0
    x = u * chord_m
    return np.concatenate([np.stack([x, y], 1), np.stack([x[-2:0:-1], -y[-2:0:-1]], 1)])


def extrude_section(sec: np.ndarray, z0: float, z1: float, n_span: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A closed 2-D section (LE → upper → TE → lower, 2n − 2 points) extruded along z and capped."""
    m = len(sec)
    n = m // 2 + 1
    zs = np.linspace(z0, z1, n_span)
    V = np.concatenate([np.column_stack([sec, np.full(m, z)]) for z in zs])
    ids = np.arange(len(zs) * m).reshape(len(zs), m)
    k = np.arange(m)
    k1 = (k + 1) % m
    F = []
    for j in range(len(zs) - 1):
        F += [np.stack([ids[j, k], ids[j, k1], ids[j + 1, k1]], 1), np.stack([ids[j, k], ids[j + 1, k1], ids[j + 1, k]], 1)]
    for row, flip in ((ids[0], True), (ids[-1], False)):
        up = row[:n]
        lo = np.concatenate([[row[0]], row[n:][::-1], [row[n - 1]]])
        cap = [[up[0], up[1], lo[1]]]
        for i in range(1, n - 2):
            cap += [[up[i], up[i + 1], lo[i + 1]], [up[i], lo[i + 1], lo[i]]]
        cap.append([up[n - 2], up[n - 1], lo[n - 2]])
        cap = np.asarray(cap)
        F.append(cap[:, ::-1] if flip else cap)
    F = np.concatenate(F).astype(np.int64)
    if signed_volume(V, F) < 0:
        F = F[:, ::-1].copy()
    return V, F


def rotate_z(points: np.ndarray, angle: float, centre_xy: tuple[float, float]) -> np.ndarray:
    """Rotate points about the vertical axis through (x, y) = centre_xy by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    out = points.copy()
    dx, dy = points[:, 0] - centre_xy[0], points[:, 1] - centre_xy[1]
    out[:, 0] = centre_xy[0] + c * dx - s * dy
    out[:, 1] = centre_xy[1] + s * dx + c * dy
    return out


def min_x_over_angles(xy: np.ndarray, limit_rad: float) -> float:
    """Exact min over δ ∈ [−limit, limit] and points of the x of R(δ)·p (rotation about z)."""
    rho = np.hypot(xy[:, 0], xy[:, 1])
    beta = np.arctan2(xy[:, 1], xy[:, 0])  # x(δ) = ρ cos(δ + β)
    cands = [rho * np.cos(beta - limit_rad), rho * np.cos(beta + limit_rad)]
    crit = np.mod(np.pi - beta + np.pi, 2.0 * np.pi) - np.pi  # δ with δ + β = π
    inside = np.abs(crit) <= limit_rad
    cands.append(np.where(inside, -rho, np.inf))
    return float(np.min(np.stack(cands)))


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Signed volume of a closed triangle mesh (positive when faces point outward)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
