"""Port types of the sampler family (SI units: metres)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("samples")
@dataclass
class Samples:
    """P_c, N_c and φ_c: the sampled surface points of all surfaces, in one array each.

    Isoline samplers emit the points of one isoline consecutively, in order along it, so
    a run of equal (surface_id, isoline_id) is a polyline of the isoline.
    """

    points: np.ndarray  # (N, 3) float64 [m] world positions p_c
    normals: np.ndarray  # (N, 3) float64 unit outward surface normals n_c
    phi: np.ndarray  # (N,) float64 [m] geodesic distance φ from the surface's root curve
    surface_id: np.ndarray  # (N,) int64 index into surface_names
    isoline_id: np.ndarray  # (N,) int64 j of the isoline φ = j·h (−1 for non-isoline samplers)
    spacing_m: float  # h: the nominal point spacing [m] (connectivity radii are tied to it)
    surface_names: list[str]

    def __len__(self) -> int:
        return int(self.points.shape[0])
