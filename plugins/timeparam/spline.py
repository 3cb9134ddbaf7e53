"""Arclength cubic spline of the C-space path and the time law that moves along it.

Paper III-E: fit a cubic spline S to {(l_i, ξ_i)} with l the arclength along Ξ in the
metric ‖Δξ‖_A = sqrt(Δξᵀ A Δξ) (A = I by default, a diagonal A via ``metric_weights``),
and evaluate dξ/dl and d²ξ/dl² at the knots.

Decisions (documented in the Trajectory type and the stage docs):
* Repeated points: rows whose step from the previous *kept* row is shorter than
  ``min_step`` are dropped (a spline cannot pass through a zero-length interval). The
  joint row shared by two consecutive segments is therefore kept once.
* Joints: the path is split into *pieces*, one cubic spline each, and the robot stops
  (l̇ = 0) where two pieces meet. A piece ends at every segment joint (contact ↔ lift-off:
  the path's direction changes abruptly there, and one global C² spline through that
  corner overshoots and produces spurious d²ξ/dl² spikes) and at any interior knot where
  the path turns by more than ``stop_angle_deg`` in the metric A. Because l̇ = 0 at both
  ends of every piece, eq. (8) separates into one independent problem per piece.
* Each piece's spline uses scipy's not-a-knot end conditions (the same as TOPP-RA's
  SplineInterpolator); a piece of two knots is a straight line.
* Densification (``densify_step``): a path step longer than this (metric A) is split into
  equal straight sub-steps before the fit. RRT-Connect lift-offs have few waypoints and
  long straight legs; a cubic spline through such sparse knots bulges far from the
  polyline the planner checked (by 0.16 in C-space on the real scene, into an obstacle).
  Cubic splines reproduce straight lines, so on densified legs S *is* the checked
  segment, and at a corner it deviates only within a few sub-steps of it.
* Deviation bound (``max_deviation``): after the fit, every piece is sampled between its
  knots and compared with the polyline (‖S(l) − lerp(ξ_k, ξ_k+1)(l)‖_A). A piece that
  leaves the polyline by more than this is split at its original corner nearest to the
  worst deviation (the robot stops there and both halves become straight-line splines),
  until every piece stays within ``max_deviation`` of the path it was given and inside
  the position limits (a blend of a path that runs along a joint limit would overshoot).
* Optional grid refinement: ``grid_subdivide`` = k adds k − 1 equally spaced grid nodes
  inside every knot interval, for a finer constraint grid than the path points.

The time law on a grid l_0 < … < l_m of one piece: l̇_i at the nodes and l̈_i constant on
each interval (eq. 8d–8e), so l(t) = l_i + l̇_i τ + ½ l̈_i τ² with τ = t − t_i.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from propcover.core.errors import InputError
from propcover.plugins.assembly.artifacts import CSpacePath


@dataclass
class Piece:
    """One cubic spline piece: knots ``k0 … k1`` (inclusive) of the de-duplicated path."""

    k0: int
    k1: int
    segment: int  # path segment this piece belongs to
    l0: float  # global arclength at its first knot
    spline: CubicSpline  # S(l − l0): (n,) per local arclength

    def eval(self, l_global: np.ndarray, order: int = 0) -> np.ndarray:
        """S^(order) at global arclengths ``l_global`` → (K, n)."""
        return self.spline(np.asarray(l_global, dtype=float) - self.l0, order)


@dataclass
class ArclengthPath:
    """The de-duplicated knots of a CSpacePath and one cubic spline per piece."""

    xi: np.ndarray  # (K, n) kept knots
    rows: np.ndarray  # (K,) row of each kept knot in the CSpacePath
    segment: np.ndarray  # (K,) segment of each kept knot
    contact: np.ndarray  # (K,) bool: the knot or a dropped repeat of it is on a contact segment
    l: np.ndarray  # (K,) global arclength at the knots (continuous across pieces)
    pieces: list[Piece]
    metric_weights: np.ndarray  # (n,) diagonal of A

    @property
    def n(self) -> int:
        return int(self.xi.shape[1])

    @property
    def length(self) -> float:
        return float(self.l[-1])

    def grid(self, subdivide: int = 1, min_intervals: int = 4) -> list[np.ndarray]:
        """Per piece, its grid of global arclengths (knots + ``subdivide − 1`` nodes between).

        A piece gets at least ``min_intervals`` intervals (its knot intervals are split
        evenly): rest to rest over a single interval is impossible with l̇ = 0 at both of
        its nodes, and a coarse grid on a short piece would be far from time-optimal.
        """
        out = []
        for p in self.pieces:
            lk = self.l[p.k0:p.k1 + 1]
            k = max(subdivide, -(-min_intervals // (len(lk) - 1)))
            if k <= 1:
                out.append(lk.copy())
                continue
            frac = np.arange(k) / k
            g = (lk[:-1, None] + np.diff(lk)[:, None] * frac[None, :]).ravel()
            out.append(np.append(g, lk[-1]))
        return out


def densify(xi: np.ndarray, rows: np.ndarray, seg: np.ndarray, contact: np.ndarray, w: np.ndarray,
            step: float, seg_is_contact: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """Split every step longer than ``step`` (metric A) into equal straight sub-steps.

    Inserted knots get row −1, the segment of the step's end knot (the step belongs to
    that segment), contact = that segment is a contact segment, and ``corner`` False;
    returns (xi, rows, seg, contact, corner) with ``corner`` True at the original knots.
    """
    d = np.diff(xi, axis=0)
    dl = np.sqrt(np.sum(w * d * d, axis=1))
    m = np.maximum(np.ceil(dl / step - 1e-9).astype(np.int64), 1)  # sub-steps per step
    k = np.repeat(np.arange(len(d)), m)
    start = np.concatenate([[0], np.cumsum(m)[:-1]])
    j = np.arange(int(m.sum())) - np.repeat(start, m)  # 0 … m−1 within a step
    f = (j / np.repeat(m, m))[:, None]
    out = np.vstack([xi[k] + f * d[k], xi[-1:]])
    orig = np.append(j == 0, True)
    kk = np.append(k, len(xi) - 1)
    nxt = np.where(orig, kk, kk + 1)  # inserted knots take their step's end knot
    new_rows = np.where(orig, rows[kk], -1)
    # original knots keep their own labels; inserted ones those of the step's end knot
    new_seg = seg[nxt]
    return out, new_rows, new_seg, np.where(orig, contact[kk], seg_is_contact[new_seg]), orig


def box_excess(piece: "Piece", box: tuple[np.ndarray, np.ndarray]) -> tuple[float, float]:
    """(worst excess of S beyond ``box`` = (lower, upper), ≤ 0 inside; its global arclength),
    exact: each DOF's cubic on each knot interval at its ends and at the roots of its
    derivative (8 samples per interval missed a 9e-6 rad overshoot of the vehicle's pitch)."""
    sp = piece.spline
    c = sp.c  # (4, m, n): S = c0 τ³ + c1 τ² + c2 τ + c3 on interval i, τ ∈ [0, h_i]
    h = np.diff(sp.x)[:, None]
    a, b, cc = 3.0 * c[0], 2.0 * c[1], c[2]  # S' = a τ² + b τ + cc
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(b * b - 4.0 * a * cc, 0.0))
        quad = np.abs(a) > 1e-300
        r1 = np.where(quad, (-b + disc) / (2.0 * a), np.where(np.abs(b) > 1e-300, -cc / b, 0.0))
        r2 = np.where(quad, (-b - disc) / (2.0 * a), 0.0)
    tau = np.stack([np.zeros_like(h * a), np.broadcast_to(h, a.shape), r1, r2])  # (4, m, n)
    tau = np.where(np.isfinite(tau) & (tau >= 0.0) & (tau <= h[None]), tau, 0.0)
    S = ((c[0][None] * tau + c[1][None]) * tau + c[2][None]) * tau + c[3][None]
    ex = np.maximum(box[0] - S, S - box[1])  # (4, m, n)
    k = np.unravel_index(int(np.argmax(ex)), ex.shape)
    return float(ex[k]), float(piece.l0 + sp.x[k[1]] + tau[k])


def polyline_deviation(piece: "Piece", l: np.ndarray, xi: np.ndarray, w: np.ndarray, per_interval: int = 8,
                       box: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float, float]:
    """(max ‖S(l) − polyline(l)‖_A, worst excess of S beyond ``box`` = (lower, upper) (≤ 0 inside,
    exact: :func:`box_excess`), the arclength of the worse of the two) over one piece's knot intervals."""
    lk = l[piece.k0:piece.k1 + 1]
    X = xi[piece.k0:piece.k1 + 1]
    f = (np.arange(1, per_interval) / per_interval)[None, :]
    lq = (lk[:-1, None] + np.diff(lk)[:, None] * f).ravel()
    lin = (X[:-1, None] + (X[1:] - X[:-1])[:, None] * f[..., None]).reshape(-1, X.shape[1])
    S = piece.eval(lq, 0)
    dev = S - lin
    e = np.sqrt(np.sum(w * dev * dev, axis=1))
    k = int(np.argmax(e))
    excess, at = -np.inf, float(lq[k])
    if box is not None:
        excess, l_box = box_excess(piece, box)
        if excess > 0:
            at = l_box
    return float(e[k]), excess, at


def build_arclength_path(path: CSpacePath, metric_weights: np.ndarray | None = None,
                         stop_angle_deg: float = 180.0, min_step: float = 1e-9, densify_step: float | None = None,
                         max_deviation: float | None = None,
                         box: tuple[np.ndarray, np.ndarray] | None = None) -> ArclengthPath:
    """Drop zero-length steps, densify, compute l in the metric A and fit one spline per piece.

    ``box`` = (pos_lower, pos_upper): pieces whose spline leaves the position limits (a
    corner blend of a path that runs along a limit) are split like those beyond
    ``max_deviation``; the knots themselves must be inside.
    """
    path.check()
    xi_all = np.asarray(path.xi, dtype=np.float64)
    n = xi_all.shape[1]
    w = np.ones(n) if metric_weights is None else np.asarray(metric_weights, dtype=np.float64)
    if w.shape != (n,) or np.any(w <= 0):
        raise InputError(f"metric_weights must be {n} positive numbers, got {w.tolist()}")
    seg_all = np.asarray(path.segment, dtype=np.int64)

    on_contact = path.contact_mask()
    keep = [0]
    contact = [bool(on_contact[0])]
    for i in range(1, len(xi_all)):  # sequential: a step is measured from the last kept row
        d = xi_all[i] - xi_all[keep[-1]]
        if np.sqrt(np.sum(w * d * d)) > min_step:
            keep.append(i)
            contact.append(bool(on_contact[i]))
        else:  # a repeat: it merges into the kept knot (e.g. a one-configuration contact segment)
            contact[-1] = contact[-1] or bool(on_contact[i])
    rows = np.asarray(keep, dtype=np.int64)
    if len(rows) < 2:
        raise InputError("cspace_path: all configurations coincide; there is nothing to time-parameterise")
    xi = xi_all[rows]
    seg = seg_all[rows]
    contact = np.asarray(contact)
    corner = np.ones(len(xi), dtype=bool)
    if densify_step is not None:
        seg_is_contact = np.array([k == "contact" for k in path.segment_kind], dtype=bool)
        xi, rows, seg, contact, corner = densify(xi, rows, seg, contact, w, densify_step, seg_is_contact)
    steps = np.diff(xi, axis=0)
    dl = np.sqrt(np.sum(w * steps * steps, axis=1))
    l = np.concatenate([[0.0], np.cumsum(dl)])

    # Break points (knot indices where one piece ends and the next begins).
    breaks = set()
    # Segment joints: the knot before the first kept knot of a new segment.
    for k in np.flatnonzero(np.diff(seg) != 0):
        breaks.add(int(k))
    if stop_angle_deg < 180.0:
        u = steps / dl[:, None]
        cosang = np.sum(w * u[:-1] * u[1:], axis=1)  # A-metric cosine between steps k−1→k, k→k+1
        sharp = np.flatnonzero(cosang < np.cos(np.radians(stop_angle_deg))) + 1
        breaks.update(int(k) for k in sharp)
    breaks.discard(0)
    breaks.discard(len(xi) - 1)
    ends = [0, *sorted(breaks), len(xi) - 1]

    def fit(k0: int, k1: int) -> Piece:
        lk = l[k0:k1 + 1] - l[k0]
        bc = "not-a-knot" if k1 - k0 >= 3 else "natural"  # 2–3 knots: line / natural parabola
        spline = CubicSpline(lk, xi[k0:k1 + 1], axis=0, bc_type=bc)
        # The piece's motion is the segment of its *second* knot: the first knot of a
        # piece after a segment joint is the shared joint configuration.
        return Piece(k0=k0, k1=k1, segment=int(seg[k0 + 1]), l0=float(l[k0]), spline=spline)

    pieces = []
    todo = [fit(k0, k1) for k0, k1 in zip(ends[:-1], ends[1:])]
    while todo:  # split pieces that leave the polyline by more than max_deviation
        pc = todo.pop(0)
        if max_deviation is not None or box is not None:
            dev, excess, l_at = polyline_deviation(pc, l, xi, w, box=box)
            inner = np.flatnonzero(corner[pc.k0 + 1:pc.k1]) + pc.k0 + 1  # original corners inside
            outside = excess > 0.0
            if outside and not inner.size:  # no corner: any inner knot (the limits come first)
                inner = np.arange(pc.k0 + 1, pc.k1)
            over = (max_deviation is not None and dev > max_deviation) or outside
            if over and inner.size:
                k = int(inner[np.argmin(np.abs(l[inner] - l_at))])
                todo[:0] = [fit(pc.k0, k), fit(k, pc.k1)]
                continue
        pieces.append(pc)
    return ArclengthPath(xi=xi, rows=rows, segment=seg, contact=np.asarray(contact), l=l, pieces=pieces, metric_weights=w)


@dataclass
class TimeLaw:
    """l̇ at the grid nodes and l̈ per interval for every piece (rest to rest)."""

    grids: list[np.ndarray]  # per piece, global arclength nodes (m_p + 1,)
    l_dot: list[np.ndarray]  # per piece (m_p + 1,), zero at both ends
    l_ddot: list[np.ndarray]  # per piece (m_p,)
    dt: list[np.ndarray]  # per piece (m_p,)


def consistent_time_law(grids: list[np.ndarray], l_dot: list[np.ndarray]) -> TimeLaw:
    """Δt and l̈ from the node velocities, exactly satisfying eq. (8d) and (8e).

    Δt_i = 2 Δl_i / (l̇_i + l̇_{i+1}) (trapezoid, 8d); l̈_i = (l̇_{i+1} − l̇_i) / Δt_i (Euler, 8e).
    """
    dts, ldds, lds = [], [], []
    for g, ld in zip(grids, l_dot):
        ld = np.maximum(np.asarray(ld, dtype=float), 0.0).copy()
        ld[0] = ld[-1] = 0.0
        dlg = np.diff(g)
        s = ld[:-1] + ld[1:]
        if np.any(s <= 0):
            raise InputError("time law: an interval has zero path velocity at both ends (no progress)")
        dt = 2.0 * dlg / s
        dts.append(dt)
        ldds.append((ld[1:] - ld[:-1]) / dt)
        lds.append(ld)
    return TimeLaw(grids=list(grids), l_dot=lds, l_ddot=ldds, dt=dts)


@dataclass
class Sampled:
    """The trajectory at the grid nodes, merged over pieces (shared joint nodes once)."""

    t: np.ndarray
    xi: np.ndarray
    xi_dot: np.ndarray
    xi_ddot: np.ndarray
    l: np.ndarray
    l_dot: np.ndarray
    l_ddot: np.ndarray
    piece: np.ndarray
    knot: np.ndarray  # index into ArclengthPath knots, −1 for inserted grid nodes


def sample_nodes(ap: ArclengthPath, law: TimeLaw) -> Sampled:
    """ξ, ξ̇ = S'l̇, ξ̈ = S'l̈ + S''l̇² at every node (ξ̈ of the interval starting there)."""
    ts, xs, vs, accs, ls, lds, ldds, pcs, knots = [], [], [], [], [], [], [], [], []
    t0 = 0.0
    for p_i, (p, g, ld, ldd, dt) in enumerate(zip(ap.pieces, law.grids, law.l_dot, law.l_ddot, law.dt)):
        first = 0 if p_i == 0 else 1  # the joint node is the previous piece's last node
        t = t0 + np.concatenate([[0.0], np.cumsum(dt)])
        ldd_node = np.append(ldd, ldd[-1])  # last node: left limit
        s1, s2 = p.eval(g, 1), p.eval(g, 2)
        xi = p.eval(g, 0)
        lk = ap.l[p.k0:p.k1 + 1]
        pos = np.searchsorted(lk, g)
        is_knot = (pos < len(lk)) & np.isclose(lk[np.minimum(pos, len(lk) - 1)], g, rtol=0, atol=1e-12)
        knot = np.where(is_knot, p.k0 + pos, -1)
        xi[is_knot] = ap.xi[knot[is_knot]]  # exact path rows at knots
        sl = slice(first, None)
        ts.append(t[sl]); xs.append(xi[sl]); vs.append((s1 * ld[:, None])[sl])
        accs.append((s1 * ldd_node[:, None] + s2 * (ld ** 2)[:, None])[sl])
        ls.append(g[sl]); lds.append(ld[sl]); ldds.append(ldd_node[sl])
        pcs.append(np.full(len(g), p_i, dtype=np.int64)[sl]); knots.append(knot[sl])
        if p_i > 0:  # the shared joint node starts this piece: its ξ̈ is this piece's right limit
            accs[-2][-1] = (s1[0] * ldd_node[0] + s2[0] * ld[0] ** 2)
            ldds[-2][-1] = ldd_node[0]
            pcs[-2][-1] = p_i
        t0 = float(t[-1])
    return Sampled(t=np.concatenate(ts), xi=np.concatenate(xs), xi_dot=np.concatenate(vs),
                   xi_ddot=np.concatenate(accs), l=np.concatenate(ls), l_dot=np.concatenate(lds),
                   l_ddot=np.concatenate(ldds), piece=np.concatenate(pcs), knot=np.concatenate(knots))


def evaluate(ap: ArclengthPath, nodes: Sampled, t_query: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                            np.ndarray, np.ndarray]:
    """The exact trajectory at times ``t_query``: (ξ, ξ̇, ξ̈, interval index), vectorised."""
    tq = np.clip(np.asarray(t_query, dtype=float), nodes.t[0], nodes.t[-1])
    i = np.clip(np.searchsorted(nodes.t, tq, side="right") - 1, 0, len(nodes.t) - 2)
    tau = tq - nodes.t[i]
    ld0, ldd = nodes.l_dot[i], nodes.l_ddot[i]
    lq = np.clip(nodes.l[i] + ld0 * tau + 0.5 * ldd * tau ** 2, nodes.l[i], nodes.l[i + 1])
    ldq = np.maximum(ld0 + ldd * tau, 0.0)
    n = ap.n
    xi, xd, xdd = np.empty((len(tq), n)), np.empty((len(tq), n)), np.empty((len(tq), n))
    pc = nodes.piece[i]
    for p_i in np.unique(pc):
        m = pc == p_i
        p = ap.pieces[int(p_i)]
        s1 = p.eval(lq[m], 1)
        xi[m] = p.eval(lq[m], 0)
        xd[m] = s1 * ldq[m, None]
        xdd[m] = s1 * ldd[m, None] + p.eval(lq[m], 2) * (ldq[m] ** 2)[:, None]
    return xi, xd, xdd, i


def path_derivatives(ap: ArclengthPath, grids: list[np.ndarray]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per piece, dξ/dl and d²ξ/dl² at its grid nodes."""
    return [p.eval(g, 1) for p, g in zip(ap.pieces, grids)], [p.eval(g, 2) for p, g in zip(ap.pieces, grids)]
