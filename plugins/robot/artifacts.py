"""Port type of the robot family: the robot (URDF, chart of ξ, limits, collision spheres)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("robot_spec")
@dataclass
class RobotSpec:
    """A robot: URDF text, the chart of ξ, limits per DOF, and collision spheres P_R.

    ξ = [η_p (3), η_o (3, roll-pitch-yaw), q (m)] for a floating base; ξ = q for a fixed
    one. Spheres are given in the frame named by ``sphere_frame`` (a URDF link/frame).
    Self-collision: ``self_pairs`` and ``self_disabled`` (see ``self_collision.py``).
    ``jerk_max`` is optional (None: the robot states no jerk limit; robot artifacts stored
    before it existed decode with None), so only a jerk-limited planner needs it.
    """

    urdf: str
    tool_frame: str
    vehicle_frame: str
    floating_base: bool
    dof_names: list[str]  # n names, e.g. ["x","y","z","roll","pitch","yaw","axis_e",...]
    pos_lower: np.ndarray  # (n,) [m | rad]
    pos_upper: np.ndarray  # (n,)
    vel_max: np.ndarray  # (n,) [m/s | rad/s]
    acc_max: np.ndarray  # (n,) [m/s² | rad/s²]
    home: np.ndarray  # (n,)
    sphere_frame: list[str]  # (S,) frame of each collision sphere
    sphere_center: np.ndarray  # (S, 3) [m] in its frame
    sphere_radius: np.ndarray  # (S,) [m]
    tool_radius_m: float  # r_t
    d_safe_m: float  # vehicle-arm clearance of eq. (2e)
    jerk_max: np.ndarray | None = None  # (n,) [m/s³ | rad/s³], or None: no jerk limit stated
    #: (P, 2) sphere index pairs the planner keeps apart (self-collision, ``self_collision.py``);
    #: None: the planner checks no self-collision (the verifier still does, on the URDF bodies)
    self_pairs: np.ndarray | None = None
    #: link pairs whose bodies may touch beyond adjacent ones: SRDF / param pairs and pairs in
    #: contact at home; None: none (robot artifacts stored before it existed)
    self_disabled: list[list[str]] | None = None

    @property
    def vehicle_clearance_applies(self) -> bool:
        """Whether eq. (2e) (tool at least d_safe ahead of the vehicle) constrains this robot:
        only a floating base is a vehicle; a fixed-base arm has none to keep clear of (its own
        links are kept apart by the self-collision pairs instead)."""
        return bool(self.floating_base)
