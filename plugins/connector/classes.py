"""Edge classes of the HL-GTSP (eq. 6: A–D) and LL-GTSP (eq. 7: E–H) and their constants B.

Both GTSPs use four classes with the same structure, coded the same way here:

    code  HL   LL   meaning
    0     A    E    surface-constrained linear connection (f_lin) between neighbours
    1     B    F    piecewise-linear surface connection (f_S) between neighbours
    2     C    G    tool lift-off costed by an RRT-Connect path
    3     D    H    any other pair (constant B_3)
   -1               no edge (same group, or the diagonal)

With N groups (a tour has at most N edges):
    B_1 = N·max W^(0) + ε,  B_2 = N·max W^(1) + ε,  B_3 = N·max W^(2) + ε,
where W^(k) are the *full* weights of class k (B_{k} included), so any tour with fewer
edges of a higher class is always cheaper: a whole tour of class-k edges costs less than
one edge of class k+1. The maximum over an empty class is taken as its lower bound
(B_k, or 0 for class 0), which keeps the order strict whatever is empty.
"""
from __future__ import annotations

import numpy as np

LINEAR, PIECEWISE, LIFTOFF, OTHER, NONE = 0, 1, 2, 3, -1
HL_NAMES = {LINEAR: "A", PIECEWISE: "B", LIFTOFF: "C", OTHER: "D"}
LL_NAMES = {LINEAR: "E", PIECEWISE: "F", LIFTOFF: "G", OTHER: "H"}


def assemble_weights(n_groups: int, klass: np.ndarray, base: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Full weight matrix W and (B_1, B_2, B_3) from edge classes and base costs.

    ``klass`` (M, M) int codes; ``base`` (M, M) the class's own cost term (‖Δξ‖_A (+Δφ),
    ℓ_S (+Δφ), ℓ_RRT; ignored for OTHER/NONE). Returns W with 0 on NONE entries (never
    used: same group) and B = [B_1, B_2, B_3].
    """
    W = np.zeros(klass.shape, dtype=np.float64)
    B = np.zeros(3)
    offset = 0.0
    for k in (LINEAR, PIECEWISE, LIFTOFF):
        m = klass == k
        w = offset + base[m]
        W[m] = w
        top = float(w.max()) if w.size else offset
        B[k] = n_groups * top + eps
        offset = B[k]
    W[klass == OTHER] = B[2]
    return W, B


def class_counts(klass: np.ndarray, names: dict[int, str]) -> dict[str, int]:
    """Number of directed edges per class name."""
    return {names[k]: int((klass == k).sum()) for k in (LINEAR, PIECEWISE, LIFTOFF, OTHER)}
