"""The paper's Table I metrics from a path, its trajectory and the robot's tool positions.

* tool path length [m]: Σ ‖Δk_t‖ over the finely resampled trajectory, in all and split
  into contact and lift-off intervals (the interval's segment kind decides).
* min distance to obstacles [cm]: min over samples of the exact d_O (python-fcl), also the
  SDF value.
* sharp turns (> ``sharp_turn_deg``, paper: 30°): on each contact segment separately, the
  tool positions k_t(ξ_i) of the path's configurations; a point is kept only if it is at
  least ``min_step_m`` (1 mm) from the previously kept one (sub-mm steps, repeated rows and
  numerical jitter have no direction); a turn is counted at each kept interior point
  where the angle between the incoming and outgoing displacement exceeds the threshold.
  Turns through a lift-off (between segments) are not counted: the tool is off the surface.
* trajectory time [s]; covered / total points (distinct non-negative ``point_ids`` on
  contact segments / ``CSpacePath.total_points``); number of lift-offs (lift-off segments).
"""
from __future__ import annotations

import numpy as np

from propcover.plugins.assembly.artifacts import CSpacePath


def count_sharp_turns(points: np.ndarray, threshold_deg: float = 30.0, min_step_m: float = 1e-3) -> int:
    """Turns sharper than ``threshold_deg`` along one polyline (see the module doc)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        return 0
    kept = [pts[0]]
    for p in pts[1:]:
        if np.linalg.norm(p - kept[-1]) >= min_step_m:
            kept.append(p)
    if len(kept) < 3:
        return 0
    d = np.diff(np.asarray(kept), axis=0)
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    cosang = np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)
    return int(np.sum(np.degrees(np.arccos(cosang)) > threshold_deg))


def table_metrics(path: CSpacePath, tool_path_rows: np.ndarray, tool_fine: np.ndarray, fine_contact: np.ndarray,
                  duration_s: float, min_d_fcl_m: float, min_d_sdf_m: float, sharp_turn_deg: float = 30.0,
                  min_step_m: float = 1e-3) -> dict:
    """Table I metrics as a JSON dict (see module doc).

    ``tool_path_rows`` (N, 3) are k_t at the path's rows; ``tool_fine`` (K, 3) at the fine
    samples and ``fine_contact`` (K−1,) the kind of each step between them.
    """
    steps = np.linalg.norm(np.diff(tool_fine, axis=0), axis=1)
    c = np.asarray(fine_contact, dtype=bool)
    seg = np.asarray(path.segment)
    kinds = list(path.segment_kind)
    turns = 0
    for s, kind in enumerate(kinds):
        if kind == "contact":
            turns += count_sharp_turns(tool_path_rows[seg == s], sharp_turn_deg, min_step_m)
    on_contact = np.array([kinds[s] == "contact" for s in seg])
    pid = np.asarray(path.point_ids)
    covered = int(len(np.unique(pid[on_contact & (pid >= 0)])))
    return {
        "tool_path_length_m": float(steps.sum()),
        "tool_path_length_contact_m": float(steps[c].sum()),
        "tool_path_length_liftoff_m": float(steps[~c].sum()),
        "min_distance_to_obstacles_cm": 100.0 * float(min_d_fcl_m),
        "min_distance_to_obstacles_sdf_cm": 100.0 * float(min_d_sdf_m),
        "sharp_turns": turns,
        "sharp_turn_threshold_deg": float(sharp_turn_deg),
        "trajectory_time_s": float(duration_s),
        "covered_points": covered,
        "total_points": int(getattr(path, "total_points", -1)),
        "liftoffs": int(sum(k == "liftoff" for k in kinds)),
        "contact_segments": int(sum(k == "contact" for k in kinds)),
    }
