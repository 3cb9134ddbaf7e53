"""Port type of the ik family: IK families per cluster after removal and splitting."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact

#: reason codes of ``IKFamilies.removed_reason`` (index = code)
REASONS = ["ok", "no_ik", "clearance", "no_go", "collision"]
OK, NO_IK, CLEARANCE, NO_GO, COLLISION = range(5)


@artifact("ik_families")
@dataclass
class IKFamilies:
    """Ξ_C and Ξ_c after paper III-B: one row per IK solution, flat arrays.

    Row t is solution ``family[t]`` (k) of cluster ``cluster[t]`` at sample point
    ``point[t]``. Within a cluster every point has exactly ``n_families[c]`` solutions
    k = 0..M_c−1, and solution k at the exemplar is solution k at every point (the k-th
    family). Rows are sorted by (cluster, family, position of the point in the cluster,
    exemplar first). Cluster ids are the *updated* ones (after removals and splits);
    ``labels[i] = −1`` marks a removed sample point, listed in ``removed`` with its reason
    code (see ``REASONS``: no_ik = no solution of (2b)–(2d) within τ; clearance = only
    solutions violating (2e); no_go = only solutions touching a no-go region; collision =
    only solutions with d_O ≤ 0).
    """

    configs: np.ndarray  # (T, n) float64 ξ
    point: np.ndarray  # (T,) int64 sample id
    cluster: np.ndarray  # (T,) int64 updated cluster id
    family: np.ndarray  # (T,) int64 k within the cluster
    d_O: np.ndarray  # (T,) float64 [m] d_O(ξ) of each solution (grid SDF)
    labels: np.ndarray  # (N,) int64 updated cluster of every sample point, −1 = removed
    exemplars: np.ndarray  # (N_C,) int64 sample id of each updated cluster's exemplar
    n_families: np.ndarray  # (N_C,) int64 M_{C_i}
    source_cluster: np.ndarray  # (N_C,) int64 input cluster each updated cluster came from
    exemplar_edges: np.ndarray  # (E_C, 2) int64 cluster pairs a < b joined by an E_c edge
    kappa: np.ndarray  # (N_C,) int64 connected-component label of each cluster
    n_components: int
    removed: np.ndarray  # (R,) int64 removed sample ids
    removed_reason: np.ndarray  # (R,) int64 codes into REASONS
    reason_names: list[str]
    tau_p_m: float  # τ_p the solutions were accepted with [m]
    tau_o: float  # τ_o, bound on |σ_t·n + 1|
    stats: dict  # counts: solves, valid solves, duplicates dropped, splits, promotions
    tool_p: np.ndarray  # (T, 3) k_t of each solution [m] (for logging, plots and quick checks)
    tool_n: np.ndarray  # (T, 3) σ_t of each solution
    points: np.ndarray  # (N, 3) copy of the sample positions (logging)
    ghost_centers: np.ndarray  # (G, S, 3) robot collision spheres of up to 3 solutions per exemplar
    ghost_cluster: np.ndarray  # (G,) cluster of each ghost
    sphere_radius: np.ndarray  # (S,) radii of the ghost spheres [m]

    def families_of(self, cluster: int) -> np.ndarray:
        """Configurations of a cluster as (M_c, N_points, n): [k, j] = family k at point j.

        Points are in the cluster's order (exemplar first), as in ``cluster_points``.
        """
        rows = np.flatnonzero(self.cluster == cluster)
        M = int(self.n_families[cluster])
        return self.configs[rows].reshape(M, -1, self.configs.shape[1])

    def cluster_points(self, cluster: int) -> np.ndarray:
        """Sample ids of a cluster's points in family order (exemplar first)."""
        rows = np.flatnonzero((self.cluster == cluster) & (self.family == 0))
        return self.point[rows]
