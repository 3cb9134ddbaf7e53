"""Port type of the simulate family: the trajectory executed in closed loop in a physics engine."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.artifacts import artifact


@artifact("simulation")
@dataclass
class Simulation:
    """States of a closed-loop execution of the planned trajectory, sampled at ``rate_hz``.

    ``simulated`` is False for ``simulate/none`` (the run asked for no simulation): every
    array is then empty and ``metrics`` is empty; the exports and the bag skip it.

    ``xi``/``xi_dot`` are the simulated states in the trajectory's chart (ξ = [x y z roll pitch
    yaw q…] for a floating base, chart rates like ``Trajectory.xi_dot``), ``xi_ref`` the
    planned ξ(t) the controller tracked. ``tool_*`` are the tool frame's origin k_t [m] and axis
    σ_t (its x, toward the surface) simulated and planned; ``tool_pos_err_m`` = ‖k_t − k_t,ref‖,
    ``tool_ang_err_rad`` the angle between σ_t and σ_t,ref. ``in_contact`` is 1 where the
    tool's contact face touches a surface being cleaned, ``normal_force_n`` the total normal
    force of those contacts [N]. ``wrench`` is the vehicle's thruster wrench in its own frame
    [N, N·m] (after saturation) and ``joint_effort`` the arm motors' torques [N·m].
    ``obstacle_contacts`` lists every pair of a robot body and a scene body that touched
    (``{"robot": body, "robot_geom": …, "scene": mesh name, "first_t_s", "steps", "max_depth_m"}``),
    the contact face on a cleaned surface excepted. ``model_xml`` is the MJCF that was
    simulated (``simulation/model.xml``; its meshes are inline, so it loads on its own), ``urdf``
    the robot's URDF (to draw the simulated robot).
    """

    method: str
    simulated: bool
    controller: str
    dof_names: list[str]
    floating_base: bool
    vehicle_frame: str
    tool_frame: str
    rate_hz: float
    t: np.ndarray  # (K,) [s]
    xi: np.ndarray  # (K, n)
    xi_dot: np.ndarray  # (K, n)
    xi_ref: np.ndarray  # (K, n)
    tool_p: np.ndarray  # (K, 3) [m]
    tool_axis: np.ndarray  # (K, 3)
    tool_p_ref: np.ndarray  # (K, 3) [m]
    tool_pos_err_m: np.ndarray  # (K,)
    tool_ang_err_rad: np.ndarray  # (K,)
    planned_contact: np.ndarray  # (K,) int8
    in_contact: np.ndarray  # (K,) int8
    normal_force_n: np.ndarray  # (K,) [N]
    wrench: np.ndarray  # (K, 6) [N, N·m] in the vehicle frame
    joint_effort: np.ndarray  # (K, m) [N·m]
    obstacle_contacts: list[dict]
    metrics: dict
    model_xml: str
    urdf: str = ""  # the robot that was simulated (its URDF, for the viewer)

    @property
    def arm_names(self) -> list[str]:
        """The arm's joint names (ξ's columns after a floating base's six)."""
        return list(self.dof_names[6 if self.floating_base else 0:])

    @classmethod
    def empty(cls, method: str = "none") -> "Simulation":
        """No simulation (``simulate/none``)."""
        z1, z3 = np.zeros(0), np.zeros((0, 3))
        return cls(method=method, simulated=False, controller="", dof_names=[], floating_base=False, vehicle_frame="",
                   tool_frame="", rate_hz=0.0, t=z1, xi=np.zeros((0, 0)), xi_dot=np.zeros((0, 0)),
                   xi_ref=np.zeros((0, 0)), tool_p=z3, tool_axis=z3, tool_p_ref=z3, tool_pos_err_m=z1,
                   tool_ang_err_rad=z1, planned_contact=np.zeros(0, np.int8), in_contact=np.zeros(0, np.int8),
                   normal_force_n=z1, wrench=np.zeros((0, 6)), joint_effort=np.zeros((0, 0)), obstacle_contacts=[],
                   metrics={}, model_xml="")
