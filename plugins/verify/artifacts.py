"""Port type of the verify family: the verification verdict, per-check worst values, metrics."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("verify_report")
@dataclass
class VerifyReport:
    """Result of checking a Trajectory against limits, obstacles, no-go regions and surfaces.

    ``checks`` holds one JSON record per check::

        {"name": "velocity", "passed": true, "value": 0.0999, "limit": 0.1, "margin": 1e-4,
         "time_s": 12.3, "where": "x", "unit": "m/s|rad/s", "samples": 51234, "rule": "..."}

    ``value`` is the worst value of the checked quantity and ``limit`` the bound it must
    satisfy (``passed`` = value within limit and the stated tolerance); ``time_s`` is where
    along the trajectory the worst value occurs and ``where`` names the DOF / sample kind.
    A report with ``passed = False`` is still produced (so it can be logged and inspected);
    :func:`propcover.plugins.verify.default.require_passed` raises VerificationError on it.

    ``exact`` summarises the exact distances of the exported robot's collision bodies to the
    scene's meshes (the closest pairs with their times). ``metrics`` are the paper's Table I quantities (see ``metrics.py``). The ``tool_*``
    arrays are the tool path sampled at the playback rate (for plots and rerun), and
    ``sphere_centers`` the robot's collision spheres at the same instants.
    """

    passed: bool
    failed: list[str]
    checks: list[dict]
    exact: dict  # the exact check of the URDF bodies (exact.ExactReport.to_json: closest pairs, samples)
    metrics: dict
    tool_t: np.ndarray  # (K,) [s]
    tool_p: np.ndarray  # (K, 3) k_t(ξ(t)) [m]
    tool_axis: np.ndarray  # (K, 3) σ_t(ξ(t))
    tool_contact: np.ndarray  # (K,) int8
    sphere_centers: np.ndarray  # (K, S, 3) [m]
    sphere_radius: np.ndarray  # (S,) [m]
