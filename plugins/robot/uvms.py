"""robot/uvms: the paper's UVMS as a generated URDF (VideoRay Defender + Reach Alpha 5 + tool).

Frames and chart (all SI)
-------------------------
* ``base_link`` = F_v, the vehicle frame: origin at the centre of the hull box, x forward
  (surge), y to port, z up (ROS convention). ξ = [x, y, z, roll, pitch, yaw, q1..q4] with
  (x, y, z) = η_p and (roll, pitch, yaw) the URDF fixed-axis angles of F_v in the world,
  R = R_z(yaw) R_y(pitch) R_x(roll); q = [axis_e, axis_d, axis_c, axis_b].
* The arm is mounted at the front face of the hull (``arm_mount_xyz_m``) with its base
  rotation axis (axis_e, the arm's own z) pointing forward (vehicle +x). The
  manufacturer's 0.124 m base_link → m3_inline offset (the paper's l0 = 12 cm inline
  module) is laid along that axis; the joint chain from m3_inline onward is scene.md's,
  verbatim.
* ``tool_link`` = F_t: origin at the centre of the cleaning surface, x along the rotation
  axis toward the surface. It sits on the forearm axis (the axis of axis_b, so the wrist
  roll q4 spins the tool about its own axis) at ``l4_m`` = 0.20 m from the elbow joint
  (the paper's l4 "including the tool"): 0.033 + 0.09975 m of arm plus a 0.06725 m tool.

d_safe = 0.5 m (eq. 2e) and reach
---------------------------------
σ_v·(k_t − η_p) is the tool's x in F_v. With the hull centre as origin the arm base is at
x = 0.3555 m, axis_e at 0.48 m, and the tool reaches up to ≈ 0.88 m straight ahead, so
d_safe = 0.5 m is feasible: it asks the tool face to be at least 2 cm in front of the
axis_e joint, i.e. in front of the whole vehicle body and the folded second arm, which
is exactly the self-collision role footnote 1 of the paper gives it.

One body: the URDF's collision geometry
---------------------------------------
The exported URDF's ``<collision>`` primitives are the robot's body: hull box, folded
second arm, every arm link, and the tool body (motor housing, and the disk from
``tool_face_gap_m`` behind the contact plane to its back). The planner's collision spheres
P_R(ξ) are computed *from those primitives* (``spheres.py``) and contain every one of them,
so a clearance the planner certifies on the spheres holds for the URDF body that anyone
can check with exact geometry (``scripts/check_exact_collision.py``, and the verifier's
``collision_exact`` check).

The contact face is left out by design: the front ``tool_face_gap_m`` of the disk (default
10 mm = τ_p (5 mm) + 5 mm) is the compliant cleaning surface that touches the blade. A
contact configuration may press the tool up to τ_p into the surface, and the rigid body
behind the face then still keeps 5 mm off a flat blade (the paper's reported minimum
distance, Table I: 0.5 ± 0.1 cm). The tool's spheres reach at most ``tool_cover_bulge_m``
(3 mm = gap − τ_p − the collision family's 2 mm planning margin) beyond the body's front:
a one-sided ring cover of the disk (30 spheres of 25 mm radius centred behind it), so a
τ_p-deep press on a flat blade is still valid for the planner, while a tilted or
curved-contact pose that would bring the disk's rim into the blade is not.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.plugins.robot.common import RobotStage, check_workspace_padding, workspace_from_surfaces
from propcover.plugins.robot.chain import build_chain
from propcover.plugins.robot.spheres import FrontLimit, spheres_from_urdf
from propcover.plugins.robot.artifacts import RobotSpec

TOOL_FRAME = "tool_link"
VEHICLE_FRAME = "base_link"
ARM_JOINTS = ["axis_e", "axis_d", "axis_c", "axis_b"]
_ELBOW_TO_TCP = 0.033 + 0.09975  # m, along the forearm (scene.md chain)
_DISK_THICKNESS = 0.02  # m


@dataclass
class UVMSParams:
    hull_size_m: list[float] = param([0.711, 0.394, 0.238], help="VideoRay Defender hull box (x, y, z) [m]")
    arm_mount_xyz_m: list[float] = param([0.3555, 0.10, -0.06],
                                         help="arm base on the hull front face, in F_v [m]")
    arm2_mount_xyz_m: list[float] = param([0.3555, -0.10, -0.06],
                                          help="second (folded) arm's base, in F_v [m]")
    arm2_folded_size_m: list[float] = param([0.124, 0.06, 0.10],
                                            help="box of the folded second arm ahead of its base [m]")
    l4_m: float = param(0.20, gt=0.14, help="elbow joint to cleaning surface along the forearm, incl. tool [m]")
    tool_radius_m: float = param(0.05, gt=0.0, help="r_t: radius of the cleaning disk [m]")
    tool_face_gap_m: float = param(0.01, gt=0.0, lt=0.02,
                                   help="the tool's collision body starts this far behind the contact plane: "
                                        "the compliant contact face in front of it is not part of the body [m]")
    tool_cover_bulge_m: float = param(0.003, gt=0.0,
                                      help="the tool's collision spheres reach at most this far beyond its body "
                                           "toward the contact plane (< tool_face_gap_m) [m]")
    tool_cover_sphere_radius_m: float = param(0.025, gt=0.0,
                                              help="radius of the spheres covering the tool disk (larger: fewer "
                                                   "spheres that bulge more behind and beside the disk) [m]")
    d_safe_m: float = param(0.5, gt=0.0, help="vehicle-arm clearance of eq. (2e) [m]")
    workspace_lower_m: list[float] = param([-2.5, -2.5, -2.5], help="vehicle position lower bound η_p [m]")
    workspace_upper_m: list[float] = param([2.5, 2.5, 2.5], help="vehicle position upper bound η_p [m]")
    workspace_padding_m: float | None = param(None, help="if set, the vehicle position bounds are the surfaces' "
                                                         "bounding box padded by this on every side [m] (scenes of "
                                                         "any size); null = workspace_lower_m / workspace_upper_m")
    rpy_lower_rad: list[float] = param([-0.7854, -0.7854, -2 * math.pi],
                                       help="vehicle roll, pitch, yaw lower bounds (assumed) [rad]")
    rpy_upper_rad: list[float] = param([0.7854, 0.7854, 2 * math.pi],
                                       help="vehicle roll, pitch, yaw upper bounds (assumed) [rad]")
    arm_lower_rad: list[float] = param([0.0, 0.0, 0.0, 0.0], help="axis_e, d, c, b lower limits (bpl xacro) [rad]")
    arm_upper_rad: list[float] = param([6.3, 3.8, 3.5, 6.2], help="axis_e, d, c, b upper limits (bpl xacro) [rad]")
    vehicle_lin_vel: float = param(0.1, gt=0.0, help="vehicle linear velocity limit [m/s] (assumed)")
    vehicle_lin_acc: float = param(0.05, gt=0.0, help="vehicle linear acceleration limit [m/s²] (assumed)")
    vehicle_ang_vel: float = param(0.1, gt=0.0, help="vehicle roll/pitch/yaw rate limit [rad/s] (assumed)")
    vehicle_ang_acc: float = param(0.05, gt=0.0, help="vehicle angular acceleration limit [rad/s²] (assumed)")
    arm_vel: float = param(0.5, gt=0.0, help="arm joint velocity limit [rad/s] (manufacturer)")
    arm_acc: float = param(0.5, gt=0.0, help="arm joint acceleration limit [rad/s²] (assumed)")
    vehicle_lin_jerk: float = param(0.5, gt=0.0, help="vehicle linear jerk limit [m/s³] (assumed: 10 × "
                                                      "vehicle_lin_acc per s, full thrust change in 0.1 s)")
    vehicle_ang_jerk: float = param(0.5, gt=0.0, help="vehicle roll/pitch/yaw jerk limit [rad/s³] (assumed: 10 × "
                                                      "vehicle_ang_acc per s)")
    arm_jerk: float = param(5.0, gt=0.0, help="arm joint jerk limit [rad/s³] (assumed: 10 × arm_acc per s)")
    home_q_rad: list[float] = param([3.1416, 1.5708, 1.5708, 3.1416], help="arm home configuration [rad]")
    sphere_cell_m: float = param(0.14, gt=0.0, help="max cell edge of the sphere cover of boxes [m]")
    self_collision: bool = param(True, help="the planner also keeps non-adjacent links apart (sphere pairs; the "
                                            "Alpha 5's limits and (2e) alone do not: m2_link reached 1.6 mm into "
                                            "m1_link; the verifier checks the URDF bodies exactly either way)")

    def validate(self, where: str) -> None:
        check_workspace_padding(self.workspace_padding_m, where)
        for name, k in (("hull_size_m", 3), ("arm_mount_xyz_m", 3), ("arm2_mount_xyz_m", 3),
                        ("arm2_folded_size_m", 3), ("workspace_lower_m", 3), ("workspace_upper_m", 3),
                        ("rpy_lower_rad", 3), ("rpy_upper_rad", 3), ("arm_lower_rad", 4),
                        ("arm_upper_rad", 4), ("home_q_rad", 4)):
            if len(getattr(self, name)) != k:
                raise ConfigError(f"{where}.{name} = {getattr(self, name)!r}: expected {k} numbers")
        lo = self.workspace_lower_m + self.rpy_lower_rad + self.arm_lower_rad
        hi = self.workspace_upper_m + self.rpy_upper_rad + self.arm_upper_rad
        for i, (a, b) in enumerate(zip(lo, hi)):
            if not a < b:
                raise ConfigError(f"{where}: lower bound {a} ≥ upper bound {b} for DOF {i}")
        if not (-math.pi / 2 < self.rpy_lower_rad[1] and self.rpy_upper_rad[1] < math.pi / 2):
            raise ConfigError(f"{where}: pitch limits {self.rpy_lower_rad[1]}..{self.rpy_upper_rad[1]} must lie "
                              f"inside (−π/2, π/2), where the roll-pitch-yaw chart is regular")
        if self.l4_m - _ELBOW_TO_TCP <= _DISK_THICKNESS:
            raise ConfigError(f"{where}.l4_m = {self.l4_m}: the tool would be shorter than its disk "
                              f"(needs l4 > {_ELBOW_TO_TCP + _DISK_THICKNESS:.5f} m)")
        if not self.tool_cover_bulge_m < self.tool_face_gap_m:
            raise ConfigError(f"{where}.tool_cover_bulge_m = {self.tool_cover_bulge_m} must be below "
                              f"tool_face_gap_m = {self.tool_face_gap_m}: the spheres would reach the contact plane")
        if not self.tool_cover_sphere_radius_m > self.tool_cover_bulge_m:
            raise ConfigError(f"{where}.tool_cover_sphere_radius_m = {self.tool_cover_sphere_radius_m} must exceed "
                              f"tool_cover_bulge_m = {self.tool_cover_bulge_m}")
        for i, (a, h, b) in enumerate(zip(self.arm_lower_rad, self.home_q_rad, self.arm_upper_rad)):
            if not a <= h <= b:
                raise ConfigError(f"{where}.home_q_rad[{i}] = {h} is outside [{a}, {b}]")


def _v(x) -> str:
    return " ".join(f"{float(t):.9g}" for t in x)


def _link(name: str, visuals: list[str], collisions: list[str]) -> str:
    vis = "".join(f"<visual>{g}</visual>" for g in visuals)
    col = "".join(f"<collision>{g}</collision>" for g in collisions)
    return f'  <link name="{name}">{vis}{col}</link>\n'


def _geom(shape: str, xyz=(0, 0, 0), rpy=(0, 0, 0)) -> str:
    return f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/><geometry>{shape}</geometry>'


def _fixed(name: str, parent: str, child: str, xyz, rpy=(0, 0, 0)) -> str:
    return (f'  <joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/></joint>\n')


def _revolute(name: str, parent: str, child: str, xyz, rpy, axis, lo, hi, vel) -> str:
    return (f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/><axis xyz="{_v(axis)}"/>'
            f'<limit lower="{lo:.9g}" upper="{hi:.9g}" velocity="{vel:.9g}" effort="9.0"/></joint>\n')


def uvms_urdf(p: UVMSParams) -> str:
    """The URDF text of the UVMS (visual + collision geometry; see the module docstring)."""
    box = lambda s: f'<box size="{_v(s)}"/>'  # noqa: E731
    cyl = lambda r, L: f'<cylinder radius="{r:.9g}" length="{L:.9g}"/>'  # noqa: E731
    tool_off = p.l4_m - _ELBOW_TO_TCP  # tcp -> cleaning surface
    upper = np.array([-0.04, 0.0, -0.1453])
    up_len = float(np.linalg.norm(upper))
    up_pitch = math.atan2(upper[0], upper[2])  # R_y(θ) e_z ∥ upper arm
    lo, hi = p.arm_lower_rad, p.arm_upper_rad
    a2 = p.arm2_folded_size_m
    housing_len = tool_off - _DISK_THICKNESS
    face_len = _DISK_THICKNESS - p.tool_face_gap_m
    s = ['<?xml version="1.0"?>\n<robot name="uvms_defender_alpha5">\n']
    s.append(_link("base_link", [_geom(box(p.hull_size_m))], [_geom(box(p.hull_size_m))]))
    s.append(_link("arm2_home", [_geom(box(a2), (a2[0] / 2, 0, 0))], [_geom(box(a2), (a2[0] / 2, 0, 0))]))
    s.append(_fixed("arm2_mount", "base_link", "arm2_home", p.arm2_mount_xyz_m))
    inline = _geom(cyl(0.02, 0.124), (0, 0, 0.062))
    s.append(_link("alpha_base_link", [inline], [inline]))
    s.append(_fixed("alpha_mount", "base_link", "alpha_base_link", p.arm_mount_xyz_m, (0, math.pi / 2, 0)))
    s.append(_link("m3_inline_link", [], []))
    s.append(_fixed("m3_inline_joint", "alpha_base_link", "m3_inline_link", (0, 0.004, 0.124)))
    shoulder = _geom(box((0.06, 0.04, 0.05)), (-0.01, 0, 0.0165))
    s.append(_link("m2_1_1_link", [shoulder], [shoulder]))
    s.append(_revolute("axis_e", "m3_inline_link", "m2_1_1_link", (0, 0, 0.014), (0, 0, 0), (0, 0, 1),
                       lo[0], hi[0], p.arm_vel))
    upper_arm = _geom(cyl(0.02, up_len), upper / 2, (0, up_pitch, 0))
    s.append(_link("m2_link", [upper_arm], [upper_arm]))
    s.append(_revolute("axis_d", "m2_1_1_link", "m2_link", (-0.02, 0, 0.033), (0, 0, 0), (0, 1, 0),
                       lo[1], hi[1], p.arm_vel))
    elbow = _geom(box((0.06, 0.04, 0.05)), (0.01, 0, 0.0165))
    s.append(_link("m2_1_3_link", [elbow], [elbow]))
    s.append(_revolute("axis_c", "m2_link", "m2_1_3_link", (-0.04, 0, -0.1453), (0, 0, 3.14159), (0, 1, 0),
                       lo[2], hi[2], p.arm_vel))
    forearm = _geom(cyl(0.02, 0.09975), (0, 0, 0.049875))
    s.append(_link("m1_link", [forearm], [forearm]))
    s.append(_revolute("axis_b", "m2_1_3_link", "m1_link", (0.02, 0, 0.033), (0, 0, 2.09439), (0, 0, -1),
                       lo[3], hi[3], p.arm_vel))
    s.append(_link("ee_link", [], []))
    s.append(_fixed("tcp", "m1_link", "ee_link", (0, 0, 0.09975)))
    along_x = (0, math.pi / 2, 0)  # cylinder axis z -> tool x
    housing = _geom(cyl(0.025, housing_len), (-_DISK_THICKNESS - housing_len / 2, 0, 0), along_x)
    disk_vis = _geom(cyl(p.tool_radius_m, _DISK_THICKNESS), (-_DISK_THICKNESS / 2, 0, 0), along_x)
    disk_col = _geom(cyl(p.tool_radius_m, face_len), (-p.tool_face_gap_m - face_len / 2, 0, 0), along_x)
    s.append(_link(TOOL_FRAME, [housing, disk_vis], [housing, disk_col]))
    s.append(_fixed("tool_mount", "ee_link", TOOL_FRAME, (0, 0, tool_off), (0, -math.pi / 2, 0)))
    s.append("</robot>\n")
    return "".join(s)


def tool_front_limit(p: UVMSParams) -> FrontLimit:
    """The contact-face rule for the tool link's spheres (see the module doc)."""
    return FrontLimit(TOOL_FRAME, p.tool_cover_bulge_m, p.tool_cover_sphere_radius_m)


def build_uvms_spec(p: UVMSParams) -> RobotSpec:
    """RobotSpec of the UVMS for params ``p``."""
    urdf = uvms_urdf(p)
    chain = build_chain(urdf, floating_base=True)
    if chain.dof_names[6:] != ARM_JOINTS:
        raise AssertionError(f"unexpected joint order {chain.dof_names[6:]}")
    frames, centres, radii = spheres_from_urdf(urdf, p.sphere_cell_m, front=tool_front_limit(p))
    n_arm = 4
    vel = [p.vehicle_lin_vel] * 3 + [p.vehicle_ang_vel] * 3 + [p.arm_vel] * n_arm
    acc = [p.vehicle_lin_acc] * 3 + [p.vehicle_ang_acc] * 3 + [p.arm_acc] * n_arm
    jerk = [p.vehicle_lin_jerk] * 3 + [p.vehicle_ang_jerk] * 3 + [p.arm_jerk] * n_arm
    lower = p.workspace_lower_m + p.rpy_lower_rad + p.arm_lower_rad
    upper = p.workspace_upper_m + p.rpy_upper_rad + p.arm_upper_rad
    home = [0.0] * 6 + list(p.home_q_rad)
    return RobotSpec(
        urdf=urdf, tool_frame=TOOL_FRAME, vehicle_frame=VEHICLE_FRAME, floating_base=True,
        dof_names=chain.dof_names, pos_lower=np.array(lower, dtype=float), pos_upper=np.array(upper, dtype=float),
        vel_max=np.array(vel, dtype=float), acc_max=np.array(acc, dtype=float), home=np.array(home, dtype=float),
        sphere_frame=frames, sphere_center=centres, sphere_radius=radii,
        tool_radius_m=float(p.tool_radius_m), d_safe_m=float(p.d_safe_m), jerk_max=np.array(jerk, dtype=float),
    )


@register
class UVMSRobot(RobotStage):
    """The paper's UVMS (VideoRay Defender + Reach Alpha 5 + cleaning disk) as a RobotSpec."""

    name = "uvms"
    version = "2"
    Params = UVMSParams
    description = "generated URDF of the VideoRay Defender + Reach Alpha 5 UVMS with the cleaning tool"

    def run(self, inputs, ctx):
        from propcover.plugins.robot.kinematics import Kinematics
        from propcover.plugins.robot.self_collision import with_self_collision

        spec, notes = with_self_collision(build_uvms_spec(self.params), self.params.self_collision)
        spec, box = workspace_from_surfaces(spec, inputs["surfaces"], self.params.workspace_padding_m)
        for msg in notes + ([box] if box else []):
            ctx.note(msg)

        kin = Kinematics(spec)
        c = kin.clearance(spec.home)
        ctx.note(f"UVMS: n = {kin.n}, {len(spec.sphere_radius)} collision spheres, "
                 f"home clearance {c:.3f} m (d_safe = {spec.d_safe_m} m)")
        return {"robot": spec}

