"""Edge classes of the HL-GTSP (eq. 6: A–D) and LL-GTSP (eq. 7: E–H) and their constants B.

Both GTSPs use four classes with the same structure, coded the same way here:

    code  HL   LL   meaning
    0     A    E    surface-constrained linear connection (f_lin) between neighbours
    1     B    F    piecewise-linear surface connection (f_S) between neighbours
    4     T    T    surface transit: a chain of A/B (E/F) edges through other nodes (ours)
    2     C    G    tool lift-off costed by an RRT-Connect path
    3     D    H    any other pair (constant B_3)
   -1               no edge (same group, or the diagonal)

Surface transit (our extension, ``surface_transit``; off = the paper): the GTSP visits
each group once, so where the neighbour graph of surface connections has no Hamiltonian
path (a cluster reachable only through a cluster already visited, a dead end of a thin
blade tip), eq. (6)/(7) can only jump with a lift-off (C/D, G/H), although the tool could
slide back over surface it has already cleaned. A T edge u → v is the shortest chain of
A/B (E/F) edges from u to v (Dijkstra on their own costs); it is a contact motion, so it
ranks with B/F (W = B_1 + chain cost) and a tour trades lift-offs for transits first.

With N groups (a tour has at most N edges):
    B_1 = N·max W^(0) + ε,  B_2 = N·max W^(1) + ε,  B_3 = N·max W^(2) + ε,
where W^(k) are the *full* weights of class k (B_{k} included), so any tour with fewer
edges of a higher class is always cheaper: a whole tour of class-k edges costs less than
one edge of class k+1. The maximum over an empty class is taken as its lower bound
(B_k, or 0 for class 0), which keeps the order strict whatever is empty.
"""
from __future__ import annotations

import numpy as np

LINEAR, PIECEWISE, LIFTOFF, OTHER, NONE, TRANSIT = 0, 1, 2, 3, -1, 4
HL_NAMES = {LINEAR: "A", PIECEWISE: "B", TRANSIT: "T", LIFTOFF: "C", OTHER: "D"}
LL_NAMES = {LINEAR: "E", PIECEWISE: "F", TRANSIT: "T", LIFTOFF: "G", OTHER: "H"}
SURFACE = (LINEAR, PIECEWISE, TRANSIT)  # the tool stays on the surface
LIFTOFFS = (LIFTOFF, OTHER)  # the tool leaves the surface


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
        m = (klass == k) | (klass == TRANSIT) if k == PIECEWISE else klass == k
        w = offset + base[m]
        W[m] = w
        top = float(w.max()) if w.size else offset
        B[k] = n_groups * top + eps
        offset = B[k]
    W[klass == OTHER] = B[2]
    return W, B


def class_counts(klass: np.ndarray, names: dict[int, str]) -> dict[str, int]:
    """Number of directed edges per class name."""
    return {names[k]: int((klass == k).sum()) for k in (LINEAR, PIECEWISE, TRANSIT, LIFTOFF, OTHER)}


def liftoff_ends(klass: np.ndarray) -> np.ndarray:
    """Node ids at either end of a class-LIFTOFF (C / G) edge, ascending: the windowed GTSP's hubs."""
    return np.unique(np.concatenate(np.nonzero(klass == LIFTOFF)))


def counts_text(counts: dict[str, int]) -> str:
    """``A 156, B 1278, C 3524`` (terminal lines: class names and counts, no dict syntax)."""
    return ", ".join(f"{name} {n}" for name, n in counts.items())


def surface_transit(klass: np.ndarray, base: np.ndarray) -> np.ndarray:
    """Turn every lift-off pair joined by a chain of surface edges into a T edge (in place).

    Shortest chains over the LINEAR/PIECEWISE edges, weighted by their ``base`` costs;
    each pair of class LIFTOFF or OTHER with a finite chain gets ``klass`` = TRANSIT and
    ``base`` = the chain cost. Returns the (M, M) int32 predecessor matrix: the chain
    u → v is read backwards from v by ``pred[u, ·]`` (−1: no chain); see ``transit_chain``.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    M = klass.shape[0]
    a, b = np.nonzero((klass == LINEAR) | (klass == PIECEWISE))
    if len(a) == 0:
        return np.full((M, M), -1, dtype=np.int32)
    w = np.maximum(base[a, b], 1e-9)  # csgraph drops explicit zeros
    graph = csr_matrix((w, (a, b)), shape=(M, M))
    dist, pred = dijkstra(graph, directed=True, return_predecessors=True)
    t = np.isfinite(dist) & np.isin(klass, LIFTOFFS)
    klass[t] = TRANSIT
    base[t] = dist[t]
    pred = pred.astype(np.int32)
    pred[pred < 0] = -1
    return pred


def transit_chain(pred: np.ndarray, u: int, v: int) -> list[int]:
    """Nodes [u, …, v] of the T edge u → v (from ``surface_transit``'s predecessors)."""
    chain = [int(v)]
    while chain[-1] != u:
        k = int(pred[u, chain[-1]])
        if k < 0 or len(chain) > pred.shape[0]:
            raise ValueError(f"no surface chain from node {u} to node {v}")
        chain.append(k)
    return chain[::-1]
