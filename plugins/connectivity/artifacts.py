"""Port types of the connectivity family."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("adjacency")
@dataclass
class Adjacency:
    """E_c: undirected point adjacency over the sample ids of a ``Samples`` artifact.

    ``triangles`` and ``points`` (optional) are the reconstructed surface the edges were
    taken from, kept for logging and plots; consumers need only ``edges``.
    """

    edges: np.ndarray  # (E, 2) int64, i < j, rows sorted and unique
    isolated: np.ndarray  # (K,) int64 ids of points with no edge
    triangles: np.ndarray | None = None  # (T, 3) int64 reconstructed mesh over the sample ids
    points: np.ndarray | None = None  # (N, 3) copy of the sample positions, for logging and plots
