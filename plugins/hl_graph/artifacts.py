"""Port type of the hl_graph family: the HL-GTSP graph of eq. (6) (paper III-C).

Nodes are the IK families at the exemplars: node m is family ``node_family[m]`` of
cluster ``node_cluster[m]`` (the GTSP set of node m is its cluster). ``edge_class[a, b]``
is 0 = A (linear), 1 = B (piecewise linear), 4 = T (surface transit), 2 = C (lift-off,
RRT-costed), 3 = D, −1 for
pairs inside one cluster. The costs themselves are in the GTSP instance produced next to it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("hl_graph")
@dataclass
class HLGraph:
    """Everything the LL stage and the logging need from the HL-GTSP construction."""

    node_cluster: np.ndarray  # (M,) int64 cluster id of each node (= GTSP set id)
    node_family: np.ndarray  # (M,) int64 IK family index k within the cluster
    node_xi: np.ndarray  # (M, n) float64 ξ_{C_i}^k at the exemplar
    exemplar: np.ndarray  # (N_C,) int64 sample id of each cluster's exemplar
    exemplar_xyz: np.ndarray  # (N_C, 3) float64 exemplar positions p_{C_i} [m]
    kappa: np.ndarray  # (N_C,) int64 component label of each cluster
    edge_class: np.ndarray  # (M, M) int8 class code (see module doc)
    B: np.ndarray  # (3,) float64 B_HL,1..3
    eps: float  # ε of the B constants
    xi_bar: np.ndarray  # (N_C, n) representative ξ̄_{C_i} = argmin ‖ξ − mean‖_A
    rep_family: np.ndarray  # (N_C,) int64 family index of ξ̄
    rrt_pairs: np.ndarray  # (P, 2) int64 cluster pairs a < b costed by one RRT-Connect path
    rrt_ok: np.ndarray  # (P,) bool planner success
    rrt_length: np.ndarray  # (P,) float64 ℓ_RRT(ξ̄_a, ξ̄_b) (inf on failure)
    rrt_path_xi: np.ndarray  # (K, n) all representative paths, concatenated (a → b)
    rrt_path_offsets: np.ndarray  # (P+1,) int64 path p = rrt_path_xi[off[p]:off[p+1]]
    rrt_path_tool: np.ndarray  # (K, 3) tool positions k_t along those paths [m] (for logging)
    fs_pairs: np.ndarray  # (Q, 2) int64 node pairs a < b of class B
    fs_paths: np.ndarray  # (Q, N_lin+2, n) their piecewise-linear paths (a → b)
    t_pred: np.ndarray  # (M, M) int32 predecessors of the T chains (connector.classes.transit_chain)
    stats: dict  # counts: edges per class, f_lin/f_S checks, planner calls and failures
