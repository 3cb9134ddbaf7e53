"""Port type of the assembly family: the C-space path Ξ with segment labels (paper III-D/E)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact
from propcover.core.errors import InputError

SEGMENT_KINDS = ("contact", "liftoff")


@artifact("cspace_path")
@dataclass
class CSpacePath:
    """Ξ = {ξ_1 … ξ_N}: the concatenated coverage path, split into labelled segments.

    Segments are maximal runs of equal ``segment`` values, numbered 0, 1, … in path order;
    ``segment_kind[k]`` says whether segment k keeps the tool on the surface ("contact":
    linear / piecewise-linear surface-constrained connections) or is a tool lift-off
    reconfiguration ("liftoff": an RRT-Connect path).

    Joints: consecutive segments *share* their joint configuration, and it is stored in
    both (the last row of segment k equals the first row of segment k+1). Consumers must
    also accept repeated rows inside a segment (a zero-length step) and a contact segment
    of a single configuration; the time parameterisers drop zero-length steps.

    ``point_ids[i]`` is the surface-sample index that configuration i covers, −1 for
    configurations between samples (interpolated or lift-off states). ``total_points`` is
    the number of surface samples the planner was asked to cover (for "covered / total");
    ``n_components`` the number of surface components of the points the tour is to cover
    (N_conn after IK, paper III-B, recounted after the LL dropped pieces too small for a
    touch-down; the lower bound on lift-offs is n_components − 1), ``n_components_after_ik``
    the count before that drop; ``n_dropped_points`` the points the LL dropped
    (``ll_graph.min_piece_points``); ``n_surface_pieces`` the number of pieces of Ξ_LL
    joined by surface-constrained (E/F) connections, the tighter bound (pieces − 1) given
    the connections the planner found.
    """

    xi: np.ndarray  # (N, n) float64 configurations [m | rad]
    segment: np.ndarray  # (N,) int64 segment index of each configuration
    segment_kind: list[str]  # per segment: "contact" | "liftoff"
    point_ids: np.ndarray  # (N,) int64 surface-sample index, −1 between points
    dof_names: list[str]  # (n,) names of ξ's components
    total_points: int = -1  # surface samples to cover (−1: unknown)
    n_components: int = -1  # N_conn after IK (paper III-B): lift-offs needed ≥ n_components − 1 (−1: unknown)
    n_surface_pieces: int = -1  # pieces of the LL graph's surface (E/F) edges: lift-offs needed ≥ this − 1
    n_components_after_ik: int = -1  # N_conn after IK, before the LL's drop (−1: unknown)
    n_dropped_points: int = 0  # points the LL left uncovered: pieces of < min_piece_points points

    def check(self) -> None:
        """Raise InputError if shapes, labels or segment numbering are inconsistent."""
        xi = np.asarray(self.xi)
        if xi.ndim != 2 or xi.shape[0] < 2:
            raise InputError(f"cspace_path: xi must be (N ≥ 2, n), got shape {xi.shape}")
        n_pts, n = xi.shape
        if not np.all(np.isfinite(xi)):
            raise InputError("cspace_path: xi contains NaN or inf")
        if len(self.dof_names) != n:
            raise InputError(f"cspace_path: {len(self.dof_names)} dof_names for {n} DOFs")
        for name, arr in (("segment", self.segment), ("point_ids", self.point_ids)):
            if np.asarray(arr).shape != (n_pts,):
                raise InputError(f"cspace_path: {name} must have shape ({n_pts},), got {np.asarray(arr).shape}")
        seg = np.asarray(self.segment)
        if seg[0] != 0 or np.any(np.diff(seg) < 0) or np.any(np.diff(seg) > 1):
            raise InputError("cspace_path: segment must count 0, 1, 2, … in path order without gaps")
        if len(self.segment_kind) != int(seg[-1]) + 1:
            raise InputError(f"cspace_path: {len(self.segment_kind)} segment_kind entries for "
                             f"{int(seg[-1]) + 1} segments")
        bad = sorted(set(self.segment_kind) - set(SEGMENT_KINDS))
        if bad:
            raise InputError(f"cspace_path: unknown segment kind(s) {bad}; expected {list(SEGMENT_KINDS)}")

    def contact_mask(self) -> np.ndarray:
        """(N,) bool: configuration i belongs to a contact segment."""
        kinds = np.array([k == "contact" for k in self.segment_kind])
        return kinds[np.asarray(self.segment, dtype=np.int64)]
