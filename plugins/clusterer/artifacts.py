"""Port types of the clusterer family."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("clusters")
@dataclass
class Clusters:
    """C, the exemplars, E_C and κ (paper III-A c).

    Every cluster is connected in E_c. Cluster ids are 0..N_C−1; component labels are
    0..n_components−1.
    """

    labels: np.ndarray  # (N,) int64 cluster id of every sample point
    exemplars: np.ndarray  # (N_C,) int64 sample id of each cluster's exemplar
    exemplar_edges: np.ndarray  # (E_C, 2) int64 cluster pairs a < b joined by an E_c edge
    kappa: np.ndarray  # (N_C,) int64 connected-component label of each cluster in G_C
    n_components: int  # N_conn
    points: np.ndarray | None = None  # (N, 3) copy of the sample positions, for logging and plots
