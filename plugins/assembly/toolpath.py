"""Second output of assembly/default: the tool path k_t(Ξ) with labels, for logging, plots and metrics."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("tool_path")
@dataclass
class ToolPath:
    """k_t(ξ_i) and σ_t(ξ_i) along the C-space path, with the path's segment labels.

    Row i belongs to configuration i of the ``CSpacePath`` of the same run.
    """

    xyz: np.ndarray  # (N, 3) tool positions [m]
    axis: np.ndarray  # (N, 3) tool x-axes σ_t
    segment: np.ndarray  # (N,) int64 as CSpacePath.segment
    segment_kind: list[str]  # as CSpacePath.segment_kind
    point_ids: np.ndarray  # (N,) int64 as CSpacePath.point_ids
    stats: dict  # edges per class used by the tour, H edges planned, planner failures, uncovered points
