"""Port type of the ll_graph family: the LL-GTSP graph of eq. (7) (paper III-D).

The guide path of the HL-GTSP, G = {g_k} (clusters) and J = {j_k} (families), fixes one IK
family per cluster, so Ξ_LL has one configuration per kept surface point: LL nodes
0..n_points−1, in guide order. Where those families leave islands (points that no surface
connection joins to the rest of their component), ``island_rounds`` appends nodes of the
clusters' other families (ours). LL node m is point ``node_point[m]`` with ξ =
``node_xi[m]`` (family ``node_family[m]`` of cluster ``node_cluster[m]``); the GTSP sets
are the points (set id = the point's first node). ``edge_class[a, b]``: 0 = E (linear),
1 = F (piecewise linear), 2 = G (lift-off with a planned RRT-Connect path), 3 = H (any
other pair, planned only if the tour uses it), −1 on the diagonal. With ``turn_cost =
headings`` the GTSP instance has ``heading_copies`` nodes per LL node (``turns.py``): a
tour's node id t is LL node t // heading_copies.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("ll_graph")
@dataclass
class LLGraph:
    """The LL-GTSP graph, its guide, and the stored F and G sub-paths."""

    guide_clusters: np.ndarray  # (N_C,) int64 G: cluster of the k-th guide node
    guide_families: np.ndarray  # (N_C,) int64 J: its IK family
    k_rrt: np.ndarray  # (R,) int64 indices k with W_HL(g_k → g_{k+1}) ≥ B_HL,2 (guide lift-offs)
    node_point: np.ndarray  # (M,) int64 sample id of each LL node
    node_cluster: np.ndarray  # (M,) int64
    node_family: np.ndarray  # (M,) int64
    node_xi: np.ndarray  # (M, n) float64 Ξ_LL
    edge_class: np.ndarray  # (M, M) int8 class code (see module doc)
    B: np.ndarray  # (3,) float64 B_LL,1..3
    eps: float
    beta: float  # β of Δφ = β|φ_i − φ_j|
    f_pairs: np.ndarray  # (Q, 2) int64 node pairs a < b of class F
    f_path_xi: np.ndarray  # (K, n) their piecewise-linear paths a → b, concatenated
    f_path_offsets: np.ndarray  # (Q+1,) int64 path q = f_path_xi[off[q]:off[q+1]] (N_lin+2 rows, more for guide chains)
    g_pairs: np.ndarray  # (P, 2) int64 node pairs a < b with a planned lift-off (class G)
    g_length: np.ndarray  # (P,) float64 ℓ_RRT
    g_path_xi: np.ndarray  # (K, n) their paths a → b, concatenated
    g_path_offsets: np.ndarray  # (P+1,) int64
    g_path_tool: np.ndarray  # (K, 3) tool positions along the G paths [m] (for logging)
    guide_xyz: np.ndarray  # (L, 3) tool polylines of the guide edges, concatenated [m]
    guide_offsets: np.ndarray  # (N_C,) int64 edge k = guide_xyz[off[k]:off[k+1]]
    guide_liftoff: np.ndarray  # (N_C − 1,) bool guide edge k is a lift-off (k ∈ K_RRT)
    guide_exemplar_xyz: np.ndarray  # (N_C, 3) exemplar positions in guide order [m]
    t_pred: np.ndarray  # (M, M) int32 predecessors of the T chains (connector.classes.transit_chain)
    liftoff_rule: str  # how G candidates were chosen (the bound on planner calls)
    stats: dict  # counts: edges per class, checks, planner calls and failures
    heading_copies: int = 1  # K: GTSP node u·K + k is LL node u with heading k (ll_graph.turn_cost; 1 = none)


@artifact("ll_surface_graph")
@dataclass
class LLSurfaceGraph:
    """(ll_graph's cached work below the node) The LL graph before eq. (7)'s isoline term: every
    step of ``build.LLBuilder`` whose result does not depend on β, the turn costs or the tiers.

    ``base`` holds the C-space cost alone (‖Δξ‖_A, ℓ_S, ℓ_RRT; T pairs carry their class, their
    cost is recomputed with β); the lift-offs are in it when they were planned without a tour
    (``liftoffs = all``). So a sweep over β or the turn terms re-plans nothing
    (``LLBuilder.surface_graph``, docs/stages/ll_graph.md)."""

    node_point: np.ndarray  # (M,) int64
    node_cluster: np.ndarray  # (M,) int64
    node_family: np.ndarray  # (M,) int64
    node_xi: np.ndarray  # (M, n) float64
    klass: np.ndarray  # (M, M) int8
    base: np.ndarray  # (M, M) float64 C-space costs, no isoline term
    f_pairs: np.ndarray  # (Q, 2) int64, a < b
    f_paths: list  # Q arrays (·, n), a → b
    liftoffs_planned: bool  # the G edges are in (liftoffs = all)
    g_pairs: np.ndarray  # (P, 2) int64 (empty unless liftoffs_planned)
    g_len: np.ndarray  # (P,) float64
    g_paths: list  # P arrays (·, n)
    stats: dict  # LLStats.as_dict() after these steps
