"""The kinematic chain of a URDF robot, read once from its pinocchio model.

Both FK implementations (batched numpy in ``kinematics.py``, symbolic CasADi in
``casadi_fk.py``) walk the same :class:`Chain`: for every pinocchio joint its parent,
its fixed placement in the parent joint frame, its motion type (revolute / prismatic)
and unit axis, and which entry of ξ drives it. This is generic for any URDF tree with
1-DOF joints (revolute, continuous, prismatic); fixed joints are merged into frames by
pinocchio.

The chart of ξ
--------------
* floating base: ξ = [x, y, z, roll, pitch, yaw, q_1 … q_m], n = 6 + m. (x, y, z) is the
  position of the URDF root link in the world and (roll, pitch, yaw) its orientation as
  URDF/ROS fixed-axis roll-pitch-yaw, R = R_z(yaw)·R_y(pitch)·R_x(roll). The chart is
  singular at pitch = ±π/2: keep the pitch limits inside (−π/2, π/2).
* fixed base: ξ = [q_1 … q_m]; the root link sits at the world origin.
q_i are ordered as pinocchio orders the joints' velocity indices (depth-first URDF order).
A continuous joint is one angle in ξ (pinocchio stores it as cos/sin).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.core.errors import InputError

REVOLUTE, PRISMATIC = 0, 1
BASE_DOF_NAMES = ["x", "y", "z", "roll", "pitch", "yaw"]

_ALIGNED = {
    "JointModelRX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelRUBX": (REVOLUTE, (1.0, 0.0, 0.0)),
    "JointModelRUBY": (REVOLUTE, (0.0, 1.0, 0.0)),
    "JointModelRUBZ": (REVOLUTE, (0.0, 0.0, 1.0)),
    "JointModelPX": (PRISMATIC, (1.0, 0.0, 0.0)),
    "JointModelPY": (PRISMATIC, (0.0, 1.0, 0.0)),
    "JointModelPZ": (PRISMATIC, (0.0, 0.0, 1.0)),
}


@dataclass
class Chain:
    """Joint tree and frames of a robot; joint 0 is the root (world, or the floating base)."""

    floating_base: bool
    n: int  # dimension of ξ
    joint_names: list[str]  # pinocchio joint names, index 0 = "universe"
    parent: np.ndarray  # (J,) int parent joint index (parent[0] = -1)
    place_R: np.ndarray  # (J, 3, 3) placement of joint j in its parent joint frame
    place_p: np.ndarray  # (J, 3)
    kind: np.ndarray  # (J,) REVOLUTE | PRISMATIC (joint 0: unused)
    axis: np.ndarray  # (J, 3) unit axis in the joint frame
    xi_index: np.ndarray  # (J,) entry of ξ driving joint j (joint 0: -1)
    unbounded: np.ndarray  # (J,) bool: continuous joint (stored as cos/sin by pinocchio)
    frame_names: list[str]
    frame_joint: np.ndarray  # (F,) parent joint of each frame
    frame_R: np.ndarray  # (F, 3, 3) frame placement in its parent joint frame
    frame_p: np.ndarray  # (F, 3)
    dof_names: list[str]  # n names
    joint_lower: np.ndarray  # (m,) URDF position limits of the joints, ξ order
    joint_upper: np.ndarray  # (m,)
    joint_velocity: np.ndarray  # (m,) URDF velocity limits (0 when absent)

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; a clear error listing the frames when it is missing."""
        try:
            return self.frame_names.index(name)
        except ValueError:
            raise InputError(f"robot has no frame {name!r}; its frames are: {sorted(set(self.frame_names))}") from None

    def ancestors(self, joint: int) -> list[int]:
        """Joints from the root (excluded) down to ``joint`` (included), root first."""
        out = []
        j = int(joint)
        while j > 0:
            out.append(j)
            j = int(self.parent[j])
        return out[::-1]


def load_model(urdf: str):
    """The pinocchio model of URDF text with a fixed root (the floating base is ours)."""
    import pinocchio as pin

    try:
        return pin.buildModelFromXML(urdf)
    except Exception as exc:  # noqa: BLE001 - pinocchio raises plain RuntimeError/ValueError
        raise InputError(f"pinocchio cannot build a model from the URDF: {exc}") from None


def build_chain(urdf: str, floating_base: bool) -> Chain:
    """Read the joint tree of ``urdf`` into a :class:`Chain` (see the module docstring)."""
    model = load_model(urdf)
    J = model.njoints
    parent = np.full(J, -1, dtype=np.int64)
    place_R = np.zeros((J, 3, 3))
    place_p = np.zeros((J, 3))
    kind = np.zeros(J, dtype=np.int64)
    axis = np.zeros((J, 3))
    xi_index = np.full(J, -1, dtype=np.int64)
    unbounded = np.zeros(J, dtype=bool)
    place_R[0] = np.eye(3)
    off = 6 if floating_base else 0
    m = model.nv
    lower = np.zeros(m)
    upper = np.zeros(m)
    vel = np.zeros(m)
    names = [""] * m
    for j in range(1, J):
        jm = model.joints[j]
        short = jm.shortname()
        if short in _ALIGNED:
            kind[j], ax = _ALIGNED[short]
            axis[j] = ax
        elif short == "JointModelRevoluteUnaligned":
            kind[j], axis[j] = REVOLUTE, np.asarray(jm.extract().axis, dtype=float)
        elif short == "JointModelRevoluteUnboundedUnaligned":
            kind[j], axis[j] = REVOLUTE, np.asarray(jm.extract().axis, dtype=float)
        elif short == "JointModelPrismaticUnaligned":
            kind[j], axis[j] = PRISMATIC, np.asarray(jm.extract().axis, dtype=float)
        else:
            raise InputError(f"URDF joint {model.names[j]!r} has pinocchio type {short}: only revolute, "
                             f"continuous and prismatic joints are supported")
        axis[j] /= np.linalg.norm(axis[j])
        unbounded[j] = "RUB" in short or "Unbounded" in short
        parent[j] = model.parents[j]
        M = model.jointPlacements[j]
        place_R[j] = M.rotation
        place_p[j] = M.translation
        iv = jm.idx_v
        xi_index[j] = off + iv
        names[iv] = model.names[j]
        if unbounded[j]:
            lower[iv], upper[iv] = -np.inf, np.inf
        else:
            lower[iv] = model.lowerPositionLimit[jm.idx_q]
            upper[iv] = model.upperPositionLimit[jm.idx_q]
        vel[iv] = model.velocityLimit[iv]
    F = model.nframes
    frame_names = [model.frames[f].name for f in range(F)]
    frame_joint = np.array([model.frames[f].parentJoint for f in range(F)], dtype=np.int64)
    frame_R = np.array([model.frames[f].placement.rotation for f in range(F)])
    frame_p = np.array([model.frames[f].placement.translation for f in range(F)])
    dof_names = (BASE_DOF_NAMES if floating_base else []) + names
    return Chain(
        floating_base=floating_base, n=off + m, joint_names=list(model.names), parent=parent,
        place_R=place_R, place_p=place_p, kind=kind, axis=axis, xi_index=xi_index,
        unbounded=unbounded, frame_names=frame_names, frame_joint=frame_joint,
        frame_R=frame_R, frame_p=frame_p, dof_names=dof_names,
        joint_lower=lower, joint_upper=upper, joint_velocity=vel,
    )


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """R = R_z(yaw)·R_y(pitch)·R_x(roll) for (B, 3) angles -> (B, 3, 3)."""
    r, p, y = rpy[:, 0], rpy[:, 1], rpy[:, 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    R = np.empty((rpy.shape[0], 3, 3))
    R[:, 0, 0] = cy * cp
    R[:, 0, 1] = cy * sp * sr - sy * cr
    R[:, 0, 2] = cy * sp * cr + sy * sr
    R[:, 1, 0] = sy * cp
    R[:, 1, 1] = sy * sp * sr + cy * cr
    R[:, 1, 2] = sy * sp * cr - cy * sr
    R[:, 2, 0] = -sp
    R[:, 2, 1] = cp * sr
    R[:, 2, 2] = cp * cr
    return R


def rpy_rate_axes(rpy: np.ndarray) -> np.ndarray:
    """World angular velocity per unit rate of (roll, pitch, yaw): (B, 3 rates, 3 xyz)."""
    p, y = rpy[:, 1], rpy[:, 2]
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    W = np.zeros((rpy.shape[0], 3, 3))
    W[:, 0] = np.stack([cy * cp, sy * cp, -sp], axis=1)  # roll about R_z R_y e_x
    W[:, 1] = np.stack([-sy, cy, np.zeros_like(y)], axis=1)  # pitch about R_z e_y
    W[:, 2, 2] = 1.0  # yaw about e_z
    return W


def to_pinocchio_q(chain: Chain, xi: np.ndarray) -> np.ndarray:
    """ξ (n,) -> pinocchio q of the model built *with* a free-flyer root (floating) or without.

    Used to cross-check against pinocchio; the free-flyer quaternion is (x, y, z, w).
    """
    import pinocchio as pin

    xi = np.asarray(xi, dtype=float)
    parts = []
    if chain.floating_base:
        R = rpy_matrix(xi[None, 3:6])[0]
        quat = pin.Quaternion(R)
        parts += [xi[:3], np.array([quat.x, quat.y, quat.z, quat.w])]
    for j in range(1, len(chain.parent)):
        v = xi[chain.xi_index[j]]
        parts.append(np.array([np.cos(v), np.sin(v)]) if chain.unbounded[j] else np.array([v]))
    # pinocchio orders q by joint index, which is also the idx_v order for 1-DOF joints
    return np.concatenate(parts) if parts else np.zeros(0)
