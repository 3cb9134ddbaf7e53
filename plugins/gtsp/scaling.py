"""Integer costs for backends that need them (LKH, external GTSP solvers), keeping precision.

The planner's costs span many orders of magnitude: the paper stacks big constants,
B_1 = N·max(W_A) + ε, B_2 = N·max(W_B) + ε, B_3 = N·max(W_C) + ε, so a lift-off edge may
cost ~N³ times a contact edge. LKH reads integers, multiplies them by PRECISION (100)
and keeps them in a C ``int``, so an edge may not exceed INT_MAX / (2·PRECISION) ≈ 1.07e7
(larger values abort the process inside LKH). A plain linear scaling into that range
would round every contact edge to 0. The scheme, in order:

1. **Shift**: subtract the smallest finite inter-set cost. Exact: every closed tour has
   exactly m edges (open paths: the dummy adds two), so all tours shift by the same amount.
   **Clamp** (when an upper-bound tour is given, i.e. for LKH): an edge whose shifted cost
   exceeds the bound tour's cost UB cannot be in an optimal tour (all edges are ≥ 0), so it
   is treated as forbidden. Exact; it takes e.g. the paper's case-(D) constant B_3 out of the
   range that has to be resolved.
2. **Tier compression** (``compress_tiers``): sort the distinct shifted values and find
   *tier breaks*, gaps that put the costs in the "lexicographic regime" the B constants are
   built for: a gap g_k between the top t of the tiers below and the bottom of the tier
   above is a break when g_k > m·(t + S_k), S_k = total span of the tiers above it. Then
   one edge of the upper tier outweighs any change in the lower tiers *and* any change of
   the residuals above, so the optimum minimises the tier counts lexicographically and
   then the sum. Each break's gap is shrunk to g'_k = min(g_k, 2·m·(t' + S_k)) (t' = the
   already compressed top below), which keeps the same regime, hence the same optimal
   tours; within a tier all differences are kept exactly (slope 1), only gaps shrink.
   This is the paper's construction rebuilt with the tightest constants.
3. **Quantise**: q = rint(s·f(c)) with the largest s that fits the budget (for LKH:
   s·(max(max f, UB) + UB) + m + 3 < budget with UB = f(upper-bound tour); for a file:
   (m+1)·max q < forbidden). For LKH this does two things. The Noon–Bean shift M = s·UB + 1
   still fits on every allowed arc. And a forbidden arc (weight = budget) costs at least
   s·UB more than M, which is more than any tour can save on its other arcs (all ≥ 0, and
   the bound tour's total is s·UB), so no tour through one beats the bound. With only
   s·(max f + UB) < budget, a clamped instance (max f ≤ UB) left a forbidden arc a mere
   s·max f above M, and LKH returned tours through case-(H) edges that the fall-back to
   the bound tour then hid. s ≥ 1 is rounded down to an integer,
   so integer inputs stay exact. Within-tier resolution: ``resolution = 1/s`` original cost
   units per integer step (each edge rounded by at most half of it, a tour by m/2 of it).

Forbidden edges (inf) get ``forbidden`` = the budget itself, above every finite value and
above every tour of finite edges. Backends always re-evaluate the returned tour on the
original float costs, so rounding can only cost optimality, never misreport a cost.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LKH_INT_MAX = 2**31 - 1


def lkh_budget(precision: int) -> int:
    """Largest safe edge weight for LKH with the given PRECISION (INT_MAX / (2·PRECISION))."""
    return LKH_INT_MAX // (2 * precision)


@dataclass
class Quantized:
    """Integer costs and how they relate to the float ones."""

    Q: np.ndarray  # (N, N) int64; intra-set entries and diagonal 0, forbidden = ``forbidden``
    scale: float  # integer units per (shifted, compressed) cost unit
    offset: float  # subtracted before scaling
    forbidden: int
    resolution: float  # original cost units per integer step within a tier (= 1/scale)
    breaks: list[dict] = field(default_factory=list)  # tier breaks found: below, above, gap, compressed gap
    clamped: int = 0  # edges dearer than the upper-bound tour, given the forbidden value

    def describe(self) -> str:
        s = f"offset {self.offset:.6g}, scale {self.scale:.6g}/unit, resolution {self.resolution:.3g}"
        if self.clamped:
            s += f"; {self.clamped} edges dearer than the bound tour treated as forbidden"
        if self.breaks:
            s += "; tier gaps " + ", ".join(f"{b['gap']:.3g}→{b['compressed_gap']:.3g}" for b in self.breaks)
        return s


def find_tier_breaks(u: np.ndarray, m_edges: int) -> list[tuple[int, float]]:
    """Tier breaks in sorted distinct values ``u`` (u[0] = 0): [(index i of the top below, gap)], top-down.

    A break between u[i] and u[i+1] requires u[i+1] - u[i] > m·(u[i] + S), S = the total
    span of the tiers above (the region above minus the gaps already accepted there).
    """
    if len(u) < 2:
        return []
    steps = np.diff(u)
    cand = np.flatnonzero(steps > m_edges * u[:-1])  # necessary condition (S ≥ 0)
    out: list[tuple[int, float]] = []
    gaps_above = 0.0
    for i in cand[::-1]:
        span_above = (u[-1] - u[i + 1]) - gaps_above
        if steps[i] > m_edges * (u[i] + span_above):
            out.append((int(i), float(steps[i])))
            gaps_above += float(steps[i])
    return out


def _compress(x: np.ndarray, u: np.ndarray, m_edges: int) -> tuple[np.ndarray, list[dict]]:
    """Apply the gap-shrinking map to values ``x`` (all of them present in ``u``)."""
    brk = sorted(find_tier_breaks(u, m_edges))  # bottom-up
    if not brk:
        return x, []
    top_total = float(u[-1])
    gaps_above_all = sum(g for _, g in brk)
    info: list[dict] = []
    removed = 0.0  # total gap removed below the current break
    knots, cum = [], []
    gaps_seen = 0.0
    for i, g in brk:
        t_comp = float(u[i]) - removed  # compressed top below this break
        gaps_seen += g
        span_above = (top_total - float(u[i + 1])) - (gaps_above_all - gaps_seen)
        base = t_comp + span_above
        g_new = g if base <= 0 else min(g, 2.0 * m_edges * base)
        removed += g - g_new
        knots.append(float(u[i + 1]))
        cum.append(removed)
        info.append({"below": float(u[i]), "above": float(u[i + 1]), "gap": g, "compressed_gap": g_new})
    knots_a, cum_a = np.array(knots), np.array(cum)
    k = np.searchsorted(knots_a, x, side="right")  # number of breaks at or below x
    sub = np.where(k > 0, cum_a[np.maximum(k - 1, 0)], 0.0)
    return x - sub, info


def quantize(C: np.ndarray, set_of_node: np.ndarray, max_int: int, *, compress_tiers: bool = True,
             tour: np.ndarray | None = None, closed_edges: int | None = None) -> Quantized:
    """Integer costs for ``C`` (inf = forbidden) within ``max_int`` (see the module docstring).

    ``tour``: nodes of a feasible closed tour (an upper bound); when given, the budget is
    ``s·(max(max, UB) + UB) + m + 3 < max_int`` (room for the Noon–Bean shift, and forbidden
    arcs dearer than any saving), else ``(m+1)·max < max_int``.
    ``closed_edges``: edges of a closed tour (default: number of sets).
    """
    son = np.asarray(set_of_node)
    m = int(son.max()) + 1
    m_edges = closed_edges or m
    inter = son[:, None] != son[None, :]
    finite = np.isfinite(C) & inter
    forbidden_mask = ~np.isfinite(C) & inter
    vals = C[finite]
    offset = float(vals.min()) if vals.size else 0.0
    x = np.zeros_like(C, dtype=np.float64)
    x[finite] = C[finite] - offset
    breaks: list[dict] = []
    clamped = 0
    if tour is not None and vals.size:
        # An optimal tour costs ≤ UB and every shifted edge ≥ 0, so no edge dearer than UB
        # can be in it: such edges become "forbidden" without changing the optimum (this
        # removes e.g. the paper's case-(D) constant B_3 from the range to be resolved).
        t = np.asarray(tour, dtype=np.int64)
        tn = np.roll(t, -1)
        if finite[t, tn].all():
            ub0 = float(x[t, tn].sum())
            above = finite & (x > ub0)
            clamped = int(above.sum())
            forbidden_mask = forbidden_mask | above
            finite = finite & ~above
            x[above] = 0.0
    if compress_tiers and vals.size:
        u = np.unique(x[finite])
        fx, breaks = _compress(x[finite], u, m_edges)
        x[finite] = fx
    fmax = float(x[finite].max()) if vals.size else 0.0
    if tour is not None:
        t = np.asarray(tour, dtype=np.int64)
        ub = float(x[t, np.roll(t, -1)].sum())
        denom = max(fmax, ub) + ub  # see 3. in the module doc: forbidden − M ≥ s·UB
        avail = max_int - 3.0 - m_edges  # rounding: the tour's integer cost exceeds s·UB by ≤ m/2
    else:
        denom = fmax * (m_edges + 1)
        avail = max_int - 1.0
    if denom <= 0:
        s = 1.0
    else:
        s = avail / denom
        if s >= 1.0:
            s = float(np.floor(s))
    Q = np.zeros(C.shape, dtype=np.int64)
    Q[finite] = np.rint(x[finite] * s).astype(np.int64)
    Q[forbidden_mask] = max_int
    return Quantized(Q=Q, scale=s, offset=offset, forbidden=int(max_int), resolution=1.0 / s, breaks=breaks,
                     clamped=clamped)
