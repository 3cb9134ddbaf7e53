"""``trajectory.mcap``: the trajectory as a ROS 2 bag that plays with no other file or node.

ROS 2 profile, CDR, zstd chunks; readable by ``ros2 bag`` (rosbag2_storage_mcap), Foxglove,
rerun and the ``mcap`` CLI. Channels (docs/outputs.md has the full table):

* one-shot, at the start time, offered reliable + transient_local (a late subscriber still
  gets them, like a latched topic): ``/robot_description`` (std_msgs/String: the exported
  URDF), ``/tf_static`` (every fixed joint's transform, and world → root for a fixed base),
  ``/uvms/arm/joint_trajectory`` (trajectory_msgs/JointTrajectory: every knot) and
  ``/uvms/vehicle/trajectory`` (trajectory_msgs/MultiDOFJointTrajectory: the vehicle pose per
  knot, floating base only);
* at every uniformly resampled instant t_u (``rate_hz`` of the trajectory), offered reliable +
  volatile: ``/clock`` (rosgraph_msgs/Clock), ``/tf`` (world → vehicle root and every arm
  joint's parent → child transform: what robot_state_publisher would publish),
  ``/joint_states`` (sensor_msgs/JointState), ``/uvms/contact`` (std_msgs/Bool) and
  ``/uvms/contact_markers`` (visualization_msgs/MarkerArray: the tool disk coloured by the
  contact state, the surface point being cleaned, the tool axis σ_t and a text label);
* with a closed-loop physics run (``simulation``, a ``Simulation`` with ``simulated``), at every
  simulated instant (the simulation's own ``rate_hz``), offered reliable + volatile:
  ``/sim/joint_states`` (sensor_msgs/JointState: simulated arm positions, velocities and motor
  torques), ``/sim/tf`` (the simulated robot's moving transforms, every frame but ``world``
  prefixed ``sim/``, so the planned and the simulated robot show side by side; its fixed joints
  go on ``/tf_static``, ``sim/``-prefixed too), ``/sim/wrench`` (geometry_msgs/WrenchStamped: the
  thrusters' body wrench in ``sim/<vehicle frame>``, floating base only) and
  ``/sim/contact_force`` (geometry_msgs/WrenchStamped: the normal force along the x of
  ``sim/<tool frame>``, the disk axis toward the surface).

Log times and header stamps are ``start_time_ns + t`` [ns since the Unix epoch]: t = 0 of the
trajectory (and of the simulation) is ``start_time_ns``. Messages are written in non-decreasing
log-time order across channels (the trajectory's topics first at equal times). Every channel
carries rosbag2's ``offered_qos_profiles`` metadata (``qos_profile``).
"""
from __future__ import annotations

import heapq
import struct
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from scipy.spatial.transform import Rotation

from propcover.export.urdf_frames import UrdfFrames, pose_matrices

#: a ``propcover.plugins.timeparam.artifacts.Trajectory`` / ``propcover.plugins.robot.artifacts.RobotSpec`` /
#: ``propcover.plugins.simulate.artifacts.Simulation``; read by attribute, so this library imports no stage family
Trajectory = Any
Robot = Any
Simulation = Any

WORLD_FRAME = "world"
#: prefix of the simulated robot's frames (``sim/base_link``); ``world`` is shared
SIM_PREFIX = "sim/"
_SEP = "=" * 80

_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_VEC3 = "float64 x\nfloat64 y\nfloat64 z\n"
_QUAT = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
_TRANSFORM = "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"


def _defs(main: str, deps: dict[str, str]) -> str:
    """A ROS 2 message definition with its dependencies, in the concatenated .msg format."""
    parts = [main.rstrip("\n")]
    for name, text in deps.items():
        parts.append(f"{_SEP}\nMSG: {name}\n{text.rstrip()}")
    return "\n".join(parts) + "\n"


_MARKER = (
    "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
    "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
    "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
    "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n"
    "string mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n")

#: ROS 2 message definitions (Humble and later: the Marker layout with texture and mesh_file)
MSGDEFS: dict[str, str] = {
    "trajectory_msgs/msg/JointTrajectory": _defs(
        "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/JointTrajectoryPoint[] points\n",
        {"std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME,
         "trajectory_msgs/JointTrajectoryPoint": "float64[] positions\nfloat64[] velocities\n"
         "float64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n",
         "builtin_interfaces/Duration": _TIME}),
    "trajectory_msgs/msg/MultiDOFJointTrajectory": _defs(
        "std_msgs/Header header\nstring[] joint_names\ntrajectory_msgs/MultiDOFJointTrajectoryPoint[] points\n",
        {"std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME,
         "trajectory_msgs/MultiDOFJointTrajectoryPoint": "geometry_msgs/Transform[] transforms\n"
         "geometry_msgs/Twist[] velocities\ngeometry_msgs/Twist[] accelerations\n"
         "builtin_interfaces/Duration time_from_start\n",
         "geometry_msgs/Transform": _TRANSFORM, "geometry_msgs/Vector3": _VEC3, "geometry_msgs/Quaternion": _QUAT,
         "geometry_msgs/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
         "builtin_interfaces/Duration": _TIME}),
    "sensor_msgs/msg/JointState": _defs(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        {"std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME}),
    "tf2_msgs/msg/TFMessage": _defs(
        "geometry_msgs/TransformStamped[] transforms\n",
        {"geometry_msgs/TransformStamped": "std_msgs/Header header\nstring child_frame_id\n"
         "geometry_msgs/Transform transform\n",
         "std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME,
         "geometry_msgs/Transform": _TRANSFORM, "geometry_msgs/Vector3": _VEC3, "geometry_msgs/Quaternion": _QUAT}),
    "geometry_msgs/msg/WrenchStamped": _defs(
        "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
        {"std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME,
         "geometry_msgs/Wrench": "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
         "geometry_msgs/Vector3": _VEC3}),
    "std_msgs/msg/Bool": "bool data\n",
    "std_msgs/msg/String": "string data\n",
    "rosgraph_msgs/msg/Clock": _defs("builtin_interfaces/Time clock\n", {"builtin_interfaces/Time": _TIME}),
    "visualization_msgs/msg/MarkerArray": _defs(
        "visualization_msgs/Marker[] markers\n",
        {"visualization_msgs/Marker": _MARKER, "std_msgs/Header": _HEADER, "builtin_interfaces/Time": _TIME,
         "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
         "geometry_msgs/Point": _VEC3, "geometry_msgs/Quaternion": _QUAT, "geometry_msgs/Vector3": _VEC3,
         "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
         "builtin_interfaces/Duration": _TIME,
         "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
         "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
         "visualization_msgs/MeshFile": "string filename\nuint8[] data\n"}),
}

TOPIC_ROBOT_DESCRIPTION = "/robot_description"
TOPIC_TF_STATIC = "/tf_static"
TOPIC_ARM_TRAJECTORY = "/uvms/arm/joint_trajectory"
TOPIC_VEHICLE_TRAJECTORY = "/uvms/vehicle/trajectory"
TOPIC_CLOCK = "/clock"
TOPIC_JOINT_STATES = "/joint_states"
TOPIC_TF = "/tf"
TOPIC_CONTACT = "/uvms/contact"
TOPIC_CONTACT_MARKERS = "/uvms/contact_markers"
TOPIC_SIM_JOINT_STATES = "/sim/joint_states"
TOPIC_SIM_TF = "/sim/tf"
TOPIC_SIM_WRENCH = "/sim/wrench"
TOPIC_SIM_CONTACT_FORCE = "/sim/contact_force"

#: topic → (message type, durability): the one-shot topics are transient_local, the streams volatile
CHANNELS: dict[str, tuple[str, str]] = {
    TOPIC_ROBOT_DESCRIPTION: ("std_msgs/msg/String", "transient_local"),
    TOPIC_TF_STATIC: ("tf2_msgs/msg/TFMessage", "transient_local"),
    TOPIC_ARM_TRAJECTORY: ("trajectory_msgs/msg/JointTrajectory", "transient_local"),
    TOPIC_VEHICLE_TRAJECTORY: ("trajectory_msgs/msg/MultiDOFJointTrajectory", "transient_local"),
    TOPIC_CLOCK: ("rosgraph_msgs/msg/Clock", "volatile"),
    TOPIC_TF: ("tf2_msgs/msg/TFMessage", "volatile"),
    TOPIC_JOINT_STATES: ("sensor_msgs/msg/JointState", "volatile"),
    TOPIC_CONTACT: ("std_msgs/msg/Bool", "volatile"),
    TOPIC_CONTACT_MARKERS: ("visualization_msgs/msg/MarkerArray", "volatile"),
    TOPIC_SIM_JOINT_STATES: ("sensor_msgs/msg/JointState", "volatile"),
    TOPIC_SIM_TF: ("tf2_msgs/msg/TFMessage", "volatile"),
    TOPIC_SIM_WRENCH: ("geometry_msgs/msg/WrenchStamped", "volatile"),
    TOPIC_SIM_CONTACT_FORCE: ("geometry_msgs/msg/WrenchStamped", "volatile"),
}
#: the channels of a simulation (written only with a ``simulation`` that ran)
SIM_TOPICS = (TOPIC_SIM_JOINT_STATES, TOPIC_SIM_TF, TOPIC_SIM_WRENCH, TOPIC_SIM_CONTACT_FORCE)

# rmw enum values, as rosbag2 writes them in bag metadata version ≤ 8 and as its MCAP storage
# plugin decodes them for a stand-alone .mcap (it reports metadata version 2): history
# KEEP_LAST = 1; reliability RELIABLE = 1; durability TRANSIENT_LOCAL = 1, VOLATILE = 2;
# liveliness AUTOMATIC = 1. Durations are RMW_DURATION_INFINITE (rmw ≥ Galactic).
_DURABILITY = {"transient_local": 1, "volatile": 2}
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"


def qos_profile(durability: str, depth: int) -> str:
    """rosbag2's ``offered_qos_profiles`` channel metadata: a YAML list of one reliable, keep-last
    profile with the given durability (``transient_local`` or ``volatile``) and queue depth."""
    return (f"- history: 1\n  depth: {int(depth)}\n  reliability: 1\n  durability: {_DURABILITY[durability]}\n"
            f"  deadline:{_INFINITE}\n  lifespan:{_INFINITE}\n  liveliness: 1\n"
            f"  liveliness_lease_duration:{_INFINITE}\n  avoid_ros_namespace_conventions: false\n")


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": int(ns // 1_000_000_000), "nanosec": int(ns % 1_000_000_000)}


def _duration(t: float) -> dict[str, int]:
    return _stamp(int(round(t * 1e9)))


def rpy_to_quat(rpy: np.ndarray) -> np.ndarray:
    """(B,3) fixed-axis roll-pitch-yaw → (B,4) quaternions x, y, z, w."""
    return Rotation.from_euler("xyz", np.atleast_2d(rpy)).as_quat()


def rpy_rates_to_omega(rpy: np.ndarray, rpy_dot: np.ndarray, rpy_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame angular velocity ω = E·ρ̇ and acceleration α = E·ρ̈ + Ė·ρ̇ for R = Rz Ry Rx."""
    _, p, y = np.atleast_2d(rpy).T
    rd, pd, yd = np.atleast_2d(rpy_dot).T
    cp, sp, cy, sy = np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    e_r = np.stack([cy * cp, sy * cp, -sp], axis=1)  # Rz Ry x̂
    e_p = np.stack([-sy, cy, np.zeros_like(y)], axis=1)  # Rz ŷ
    e_y = np.tile([0.0, 0.0, 1.0], (len(y), 1))
    omega = e_r * rd[:, None] + e_p * pd[:, None] + e_y * yd[:, None]
    de_r = np.stack([-sy * cp * yd - cy * sp * pd, cy * cp * yd - sy * sp * pd, -cp * pd], axis=1)
    de_p = np.stack([-cy * yd, -sy * yd, np.zeros_like(y)], axis=1)
    acc = np.atleast_2d(rpy_ddot)
    alpha = e_r * acc[:, 0:1] + e_p * acc[:, 1:2] + e_y * acc[:, 2:3] + de_r * rd[:, None] + de_p * pd[:, None]
    return omega, alpha


def _split(traj: Trajectory) -> tuple[int, list[str]]:
    """Number of vehicle DOFs at the front of ξ (6 or 0) and the arm joint names."""
    nv = 6 if traj.floating_base else 0
    return nv, list(traj.dof_names[nv:])


def _tf(stamp: dict[str, int], parent: str, child: str, t: np.ndarray, q: np.ndarray) -> dict[str, Any]:
    return {"header": {"stamp": stamp, "frame_id": parent}, "child_frame_id": child,
            "transform": {"translation": dict(zip("xyz", t.tolist())), "rotation": dict(zip("xyzw", q.tolist()))}}


def _static_tfs(stamp: dict[str, int], static: list[Any], frame: Any = lambda name: name) -> list[dict[str, Any]]:
    """The fixed joints' transforms at ``stamp``, their frames named by ``frame`` (``sim_frame``
    for the simulated robot)."""
    return [_tf(stamp, frame(j.parent), frame(j.child), *(a[0] for a in j.transform(0.0))) for j in static]


def _tf_template(w: Any, topic: str, links: list[tuple[str, str]]) -> "StreamTemplate":
    """The TFMessage stream of ``links`` (parent, child): each message's numbers are 7 per link,
    translation then quaternion x y z w (:func:`_tf_numbers`)."""
    return StreamTemplate(w.encoder(topic), lambda sec, nsec, f, shape: {"transforms": [
        _tf({"sec": sec, "nanosec": nsec}, a, b, f[7 * i:7 * i + 3], f[7 * i + 3:7 * i + 7])
        for i, (a, b) in enumerate(links)]})


def _tf_numbers(X: np.ndarray, nv: int, arm: list[str], moving: list[Any]) -> np.ndarray:
    """(K, 7·L) numbers of the moving transforms at the configurations ``X`` (K, n): world → root
    from x y z roll pitch yaw for a floating base (nv = 6), then every moving joint's transform."""
    cols = [np.concatenate([X[:, :3], rpy_to_quat(X[:, 3:6])], axis=1)] if nv else []
    cols += [np.concatenate(j.transform(X[:, nv + arm.index(j.name)]), axis=1) for j in moving]
    return np.concatenate(cols, axis=1) if cols else np.zeros((len(X), 0))


@dataclass
class RobotFrames:
    """What the MCAP shows of the robot: its URDF tree, root and tool frame, tool disk radius."""

    urdf: str
    tree: UrdfFrames
    tool_frame: str
    tool_radius_m: float

    @staticmethod
    def of(robot: Robot | None) -> "RobotFrames | None":
        """From a RobotSpec-like object (``urdf``, ``tool_frame``, ``tool_radius_m``), or None when it
        has no URDF with links (then the MCAP has only the trajectory channels)."""
        urdf = getattr(robot, "urdf", None)
        if not urdf:
            return None
        tree = UrdfFrames.parse(urdf)
        if not tree.links:
            return None
        return RobotFrames(urdf=urdf, tree=tree, tool_frame=str(getattr(robot, "tool_frame", "")),
                           tool_radius_m=float(getattr(robot, "tool_radius_m", 0.05)))


def tool_poses(frames: RobotFrames, traj: Trajectory) -> np.ndarray:
    """World poses (M,4,4) of the tool frame at the resampled instants t_u: origin = k_t [m], x-axis = σ_t."""
    nv, arm = _split(traj)
    M = len(traj.t_u)
    root = pose_matrices(traj.xi_u[:, :3], traj.xi_u[:, 3:6]) if nv else np.tile(np.eye(4), (M, 1, 1))
    q = {name: traj.xi_u[:, nv + k] for k, name in enumerate(arm)}
    return frames.tree.link_pose(frames.tool_frame, root, q)


_GREEN = {"r": 0.12, "g": 0.71, "b": 0.24, "a": 0.85}
_ORANGE = {"r": 0.94, "g": 0.55, "b": 0.08, "a": 0.85}
_WHITE = {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0}
_Z_TO_X = Rotation.from_euler("y", np.pi / 2)  # a cylinder marker's axis is its z; the tool's σ_t is its x


def _marker(stamp: dict[str, int], ns: str, mid: int, mtype: int, action: int, pos: np.ndarray, quat: np.ndarray,
            scale: tuple[float, float, float], color: dict[str, float], points: tuple[np.ndarray, ...] = (),
            text: str = "") -> dict[str, Any]:
    return {"header": {"stamp": stamp, "frame_id": WORLD_FRAME}, "ns": ns, "id": mid, "type": mtype,
            "action": action, "pose": {"position": dict(zip("xyz", pos.tolist())),
                                       "orientation": dict(zip("xyzw", quat.tolist()))},
            "scale": dict(zip("xyz", scale)), "color": color, "lifetime": {"sec": 0, "nanosec": 0},
            "frame_locked": False, "points": [dict(zip("xyz", p.tolist())) for p in points], "colors": [],
            "texture_resource": "", "texture": {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
                                                "format": "", "data": b""},
            "uv_coordinates": [], "text": text, "mesh_resource": "", "mesh_file": {"filename": "", "data": b""},
            "mesh_use_embedded_materials": False}


def marker_numbers(p: np.ndarray, sigma: np.ndarray, disk_quat: np.ndarray) -> np.ndarray:
    """The float64 numbers of :func:`contact_markers` per instant (M, 19): disk position and
    orientation, cleaned point, the tool axis's two points, the label's position."""
    p, sigma, disk_quat = (np.atleast_2d(np.asarray(a, float)) for a in (p, sigma, disk_quat))
    return np.concatenate([p, disk_quat, p, p - 0.1 * sigma, p, p + np.array([0.0, 0.0, 0.12])], axis=1)


def contact_markers(stamp: dict[str, int], p: np.ndarray | None, sigma: np.ndarray | None,
                    disk_quat: np.ndarray | None, contact: bool, radius_m: float,
                    points: np.ndarray | None = None) -> dict[str, Any]:
    """The MarkerArray of one instant (frame ``world``): ns ``tool_disk`` (a cylinder of the tool
    radius on σ_t, green on contact, orange on lift-off), ``cleaned_point`` (a 2 cm sphere at k_t,
    the surface point being cleaned; deleted during lift-offs), ``tool_axis`` (an arrow along σ_t
    ending at k_t) and ``state`` (the text ``contact`` / ``lift-off``). ``p`` = k_t [m], ``sigma`` =
    σ_t, ``disk_quat`` the cylinder's orientation (its z-axis on σ_t); or ``points``, the
    instant's :func:`marker_numbers` (each number used once, as the stream template needs)."""
    f = marker_numbers(p, sigma, disk_quat)[0] if points is None else np.asarray(points, float)
    unit = np.array([0.0, 0.0, 0.0, 1.0])
    color = _GREEN if contact else _ORANGE
    return {"markers": [
        _marker(stamp, "tool_disk", 0, 3, 0, f[0:3], f[3:7], (2 * radius_m, 2 * radius_m, 0.01), color),
        _marker(stamp, "cleaned_point", 1, 2, 0 if contact else 2, f[7:10], unit, (0.02, 0.02, 0.02), _GREEN),
        _marker(stamp, "tool_axis", 2, 0, 0, np.zeros(3), unit, (0.005, 0.01, 0.02), _WHITE,
                points=(f[10:13], f[13:16])),
        _marker(stamp, "state", 3, 9, 0, f[16:19], unit, (0.0, 0.0, 0.04), color,
                text="contact" if contact else "lift-off"),
    ]}


_SEC_SENTINEL = 0x5EC05EC0  # int32 seconds of a template's stamps (a pattern no other field takes)
_NSEC_SENTINEL = 0x3A5A3A5A  # uint32 nanoseconds of a template's stamps


class StreamTemplate:
    """A stream topic's CDR bytes from a template: one library encoding per message *shape*
    (everything but the stamps and the float64 numbers: strings, sequence lengths, colours),
    with the stamps and numbers of each instant packed in at the offsets they take.

    The library encoder (mcap_ros2) is pure Python, field by field; the streams repeat one
    layout thousands of times (docs/outputs.md). ``make(sec, nanosec, f, shape)``
    builds the message dict from a stamp, the float64 values ``f`` (each used once) and the
    shape. A template is learnt by encoding the message with sentinel stamps and distinct
    sentinel floats, locating each one in the bytes, and checking it: the patched bytes of
    the first real message must equal the library's, or that shape keeps the library encoder.
    """

    def __init__(self, encode: Callable[[Any], bytes], make: Callable[..., dict[str, Any]]) -> None:
        self.encode_library, self.make = encode, make
        self.templates: dict[Any, tuple[bytes, list[int], list[int], list[int]] | None] = {}

    def _learn(self, shape: Any, n: int) -> tuple[bytes, list[int], list[int], list[int]] | None:
        floats = [1.0e-200 * (1.0 + k / 7.0 + 1e-6) for k in range(n)]  # distinct, never a real value
        data = self.encode_library(self.make(_SEC_SENTINEL, _NSEC_SENTINEL, np.asarray(floats), shape))

        def where(pattern: bytes) -> list[int]:
            out, i = [], data.find(pattern)
            while i >= 0:
                out.append(i)
                i = data.find(pattern, i + 1)
            return out

        secs, nsecs = where(struct.pack("<i", _SEC_SENTINEL)), where(struct.pack("<I", _NSEC_SENTINEL))
        offs = [where(struct.pack("<d", v)) for v in floats]
        if len(secs) != len(nsecs) or any(len(o) != 1 for o in offs):
            return None  # a sentinel is ambiguous in this layout: keep the library encoder
        return data, secs, nsecs, [o[0] for o in offs]

    def encode(self, sec: int, nanosec: int, f: np.ndarray, shape: Any) -> bytes:
        """CDR bytes of ``make(sec, nanosec, f, shape)``."""
        if shape not in self.templates:  # learn it, and check it on this first real message
            t = self._learn(shape, len(f))
            real = self.encode_library(self.make(sec, nanosec, f, shape))
            self.templates[shape] = t if t is not None and self._patch(t, sec, nanosec, f) == real else None
            return real
        t = self.templates[shape]
        if t is None:
            return self.encode_library(self.make(sec, nanosec, f, shape))
        return self._patch(t, sec, nanosec, f)

    def encode_all(self, sec: np.ndarray, nanosec: np.ndarray, F: np.ndarray, shapes: list[Any]) -> list[bytes]:
        """``encode`` of every instant k (``sec[k]``, ``nanosec[k]``, ``F[k]``, ``shapes[k]``) at
        once: per shape, the template's bytes tiled into an (n, L) array and the stamps and
        numbers written column-wise, so the bytes are those ``encode`` gives, without its
        per-message Python loop over fields."""
        sec, nanosec = np.asarray(sec, dtype=np.int64), np.asarray(nanosec, dtype=np.int64)
        F = np.asarray(F, dtype=np.float64).reshape(len(sec), -1)
        out: list[bytes] = [b""] * len(sec)
        rows: dict[Any, list[int]] = {}
        for k, shape in enumerate(shapes):
            rows.setdefault(shape, []).append(k)
        for shape, ks in rows.items():
            first = ks[0]
            out[first] = self.encode(int(sec[first]), int(nanosec[first]), F[first], shape)  # learns and checks
            rest = np.array(ks[1:], dtype=np.int64)
            t = self.templates.get(shape)
            if not len(rest):
                continue
            if t is None:
                for k in rest.tolist():
                    out[k] = self.encode(int(sec[k]), int(nanosec[k]), F[k], shape)
                continue
            data, secs, nsecs, offs = t
            buf = np.tile(np.frombuffer(data, dtype=np.uint8), (len(rest), 1))
            s4 = sec[rest].astype("<i4").view(np.uint8).reshape(-1, 4)
            n4 = nanosec[rest].astype("<u4").view(np.uint8).reshape(-1, 4)
            for i in secs:
                buf[:, i:i + 4] = s4
            for i in nsecs:
                buf[:, i:i + 4] = n4
            for j, i in enumerate(offs):
                buf[:, i:i + 8] = np.ascontiguousarray(F[rest, j]).astype("<f8").view(np.uint8).reshape(-1, 8)
            blob, L = buf.tobytes(), buf.shape[1]  # one copy; slicing bytes is cheaper than a tobytes per row
            for r, k in enumerate(rest.tolist()):
                out[k] = blob[r * L:(r + 1) * L]
        return out

    @staticmethod
    def _patch(t: tuple[bytes, list[int], list[int], list[int]], sec: int, nanosec: int, f: np.ndarray) -> bytes:
        data, secs, nsecs, offs = t
        buf = bytearray(data)
        for i in secs:
            struct.pack_into("<i", buf, i, sec)
        for i in nsecs:
            struct.pack_into("<I", buf, i, nanosec)
        for i, v in zip(offs, np.asarray(f, dtype=np.float64).tolist()):
            struct.pack_into("<d", buf, i, v)
        return bytes(buf)


_MESSAGE_HEAD = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel_id", "<u2"), ("sequence", "<u4"),
                          ("log_time", "<u8"), ("publish_time", "<u8")])  # an MCAP Message record before its data


def add_messages(writer: Any, channel_ids: list[int], sequences: list[int], log_times_ns: list[int],
                 datas: list[bytes]) -> None:
    """``writer.add_message(c, log_time=t, data=d, publish_time=t, sequence=s)`` for every message in
    order, on an ``mcap.writer.Writer`` (1.6, chunked): the same file, byte for byte, without the
    library's per-message Python calls (~13 µs each; a Test 2 bag has ~190,000 messages).

    The messages go into the writer's own chunk builder, index and statistics (its private
    state, pinned by constraints.txt) in runs that end where ``add_message`` would close a chunk:
    after the first message that takes the chunk past ``chunk_size``. A writer without chunks,
    or of another layout, takes the library's calls (``tests/export/test_ros2_bag.py`` checks both).
    """
    from mcap.opcode import Opcode
    from mcap.records import MessageIndex

    n = len(datas)
    builder = getattr(writer, "_Writer__chunk_builder", None)
    stats = getattr(writer, "_Writer__statistics", None)
    size = getattr(writer, "_Writer__chunk_size", None)
    finalize = getattr(writer, "_Writer__finalize_chunk", None)
    if not n or builder is None or stats is None or size is None or finalize is None:
        for c, s, t, d in zip(channel_ids, sequences, log_times_ns, datas):
            writer.add_message(c, log_time=t, data=d, publish_time=t, sequence=s)
        return
    times = np.asarray(log_times_ns, dtype=np.int64)
    cid = np.asarray(channel_ids, dtype=np.int64)
    rec_len = np.fromiter(map(len, datas), dtype=np.int64, count=n) + _MESSAGE_HEAD.itemsize
    head = np.empty(n, dtype=_MESSAGE_HEAD)
    head["opcode"], head["length"] = int(Opcode.MESSAGE), rec_len - 9
    head["channel_id"], head["sequence"] = cid, np.asarray(sequences, dtype=np.int64)
    head["log_time"], head["publish_time"] = times, times
    raw = head.tobytes()
    w = _MESSAGE_HEAD.itemsize
    total = np.concatenate([[0], np.cumsum(rec_len)])  # bytes of messages 0..k-1
    i = 0
    while i < n:
        ends = builder.count + total[i + 1:] - total[i]  # the chunk's size after each message from i
        over = np.flatnonzero(ends > size)
        j = i + (int(over[0]) + 1 if len(over) else n - i)  # messages i..j-1 join this chunk
        offsets = (ends[: j - i] - rec_len[i:j]).tolist()
        seg_t, seg_c = times[i:j], cid[i:j]
        lo, hi = int(seg_t.min()), int(seg_t.max())
        stats.message_start_time = lo if stats.message_count == 0 else min(lo, stats.message_start_time)
        stats.message_end_time = max(hi, stats.message_end_time)
        builder.message_start_time = lo if builder.num_messages == 0 else min(lo, builder.message_start_time)
        builder.message_end_time = max(hi, builder.message_end_time)
        t_list, c_list = seg_t.tolist(), seg_c.tolist()
        for c in dict.fromkeys(c_list):  # channels in their first-message order, as add_message inserts them
            if not builder.message_indices.get(c):
                builder.message_indices[c] = MessageIndex(channel_id=c, records=[])
        for c, t, off in zip(c_list, t_list, offsets):
            builder.message_indices[c].records.append((t, off))
        for c, k in Counter(c_list).items():  # first-message order: the summary's statistics keep it
            stats.channel_message_counts[c] += k
        stats.message_count += j - i
        builder.num_messages += j - i
        builder.record_writer.write(b"".join(x for k in range(i, j) for x in (raw[k * w:(k + 1) * w], datas[k])))
        if builder.count > size:
            finalize()
        i = j


class _Writer:
    """MCAP writer (ROS 2 profile) whose channels carry QoS metadata: ``mcap.writer.Writer`` for the
    records and mcap_ros2's CDR encoder for the messages (mcap_ros2's own Writer registers
    channels without metadata)."""

    def __init__(self, fh: Any) -> None:
        from mcap.writer import Writer
        from mcap_ros2 import __version__ as ros2_version
        from mcap_ros2._dynamic import serialize_dynamic

        self._serialize = serialize_dynamic
        self.w = Writer(fh)
        self.w.start(profile="ros2", library=f"propcover mcap-ros2-support/{ros2_version}")
        self.channels: dict[str, tuple[int, Callable[[Any], bytes]]] = {}
        self.seq: dict[str, int] = {}
        self.schemas: dict[str, int] = {}

    def channel(self, topic: str, depth: int = 10) -> None:
        """Register ``topic`` with its type from CHANNELS and its QoS metadata."""
        mtype, durability = CHANNELS[topic]
        if mtype not in self.schemas:
            self.schemas[mtype] = self.w.register_schema(mtype, "ros2msg", MSGDEFS[mtype].encode())
        encoder = self._serialize(mtype, MSGDEFS[mtype])[mtype]
        cid = self.w.register_channel(topic, "cdr", self.schemas[mtype],
                                      metadata={"offered_qos_profiles": qos_profile(durability, depth)})
        self.channels[topic] = (cid, encoder)
        self.seq[topic] = 0

    def write(self, topic: str, message: dict[str, Any], log_time_ns: int) -> None:
        cid, encoder = self.channels[topic]
        self.w.add_message(cid, log_time=log_time_ns, data=encoder(message), publish_time=log_time_ns,
                           sequence=self.seq[topic])
        self.seq[topic] += 1

    def write_many(self, topics: list[str], datas: list[bytes], log_times_ns: list[int]) -> None:
        """Messages already CDR-encoded (``StreamTemplate``), message k on ``topics[k]`` at
        ``log_times_ns[k]`` (= its publish time), in order and in bulk (:func:`add_messages`)."""
        cids, seqs = [], []
        for topic in topics:
            cids.append(self.channels[topic][0])
            seqs.append(self.seq[topic])
            self.seq[topic] += 1
        add_messages(self.w, cids, seqs, log_times_ns, datas)

    def encoder(self, topic: str) -> Callable[[Any], bytes]:
        """The library's CDR encoder of ``topic``'s message type."""
        return self.channels[topic][1]

    def finish(self) -> None:
        self.w.finish()


def sim_frame(name: str) -> str:
    """The simulated robot's name of frame ``name``: ``sim/<name>``; ``world`` is shared."""
    return name if name == WORLD_FRAME else SIM_PREFIX + name


def _ran(simulation: Simulation | None) -> bool:
    """Whether ``simulation`` holds states to write: given, ``simulated`` and with samples."""
    return simulation is not None and bool(getattr(simulation, "simulated", False)) and len(simulation.t) > 0


def _sim_arrays(simulation: Simulation) -> tuple[int, list[str], dict[str, np.ndarray]]:
    """nv (6 or 0), the arm joint names and the arrays of ``simulation`` the bag reads, their
    shapes checked: ``ValueError`` names the first that does not fit t (K,)."""
    nv = 6 if simulation.floating_base else 0
    arm = list(simulation.arm_names)
    t = np.asarray(simulation.t, dtype=float).reshape(-1)
    K, n = len(t), nv + len(arm)
    a = {"t": t}
    for name, shape in (("xi", (K, n)), ("xi_dot", (K, n)), ("joint_effort", (K, len(arm))),
                        ("normal_force_n", (K,))) + ((("wrench", (K, 6)),) if nv else ()):
        a[name] = np.asarray(getattr(simulation, name), dtype=float)
        if a[name].shape != shape:
            raise ValueError(f"simulation.{name} has shape {a[name].shape}; {shape} expected "
                             f"(K = {K} samples of simulation.t, {n} DOFs of simulation.dof_names)")
    return nv, arm, a


def write_mcap(traj: Trajectory, robot: Robot | None, path: Path, start_time_ns: int | None = None,
               metadata: dict[str, dict[str, str]] | None = None, simulation: Simulation | None = None) -> Path:
    """Write ``trajectory.mcap`` (ROS 2 profile, CDR) for ``traj`` and the robot it moves.

    ``robot`` (a RobotSpec: ``urdf``, ``tool_frame``, ``tool_radius_m``) adds
    ``/robot_description``, ``/tf_static``, the joints on ``/tf`` and the contact markers; without
    it only the trajectory channels are written. ``start_time_ns`` [ns since the Unix epoch] is
    the log time of t = 0; None takes the wall clock now (the playback stage passes the run's
    start, or ``playback.start_time``). ``metadata`` {name: {key: value}} adds MCAP metadata records.

    ``simulation`` (a ``Simulation``: the closed-loop physics run) adds, when it ran
    (``simulated`` and samples in ``t``), ``/sim/joint_states``, ``/sim/tf`` (frames ``sim/…``),
    ``/sim/wrench`` (floating base) and ``/sim/contact_force`` at its instants ``t`` (its own
    ``rate_hz``), and the ``sim/`` fixed joints on ``/tf_static``; None or a simulation that did
    not run (``Simulation.empty()``) writes the same bytes as no argument.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    start = int(time.time_ns() if start_time_ns is None else start_time_ns)
    frames = RobotFrames.of(robot)
    nv, arm = _split(traj)
    root = frames.tree.root if frames else (getattr(robot, "vehicle_frame", None) or traj.vehicle_frame)
    static, moving = frames.tree.split(arm) if frames else ([], [])
    sim = _ran(simulation)
    snv, s_links = 0, []
    if sim:
        snv, sarm, sa = _sim_arrays(simulation)
        s_static, s_moving = frames.tree.split(sarm) if frames else ([], [])
        s_links = ([(WORLD_FRAME, sim_frame(root))] if snv else []) + [(sim_frame(j.parent), sim_frame(j.child))
                                                                        for j in s_moving]
    s0 = _stamp(start)
    with open(path, "wb") as fh:
        w = _Writer(fh)
        one_shot = [TOPIC_ROBOT_DESCRIPTION, TOPIC_TF_STATIC] if frames else []
        one_shot += [TOPIC_ARM_TRAJECTORY] + ([TOPIC_VEHICLE_TRAJECTORY] if nv else [])
        streams = [TOPIC_CLOCK, TOPIC_JOINT_STATES, TOPIC_CONTACT]
        streams += [TOPIC_TF] if (nv or moving) else []
        streams += [TOPIC_CONTACT_MARKERS] if frames and frames.tool_frame in frames.tree.links else []
        sim_streams = ([TOPIC_SIM_JOINT_STATES] + ([TOPIC_SIM_TF] if s_links else [])
                       + ([TOPIC_SIM_WRENCH] if snv else []) + [TOPIC_SIM_CONTACT_FORCE]) if sim else []
        for topic in one_shot:
            w.channel(topic, depth=1)
        for topic in streams + sim_streams:
            w.channel(topic, depth=10)

        if frames:
            w.write(TOPIC_ROBOT_DESCRIPTION, {"data": frames.urdf}, start)
            tfs = _static_tfs(s0, static)
            if not nv and root != WORLD_FRAME:  # a fixed base stands at the world origin
                tfs.insert(0, _tf(s0, WORLD_FRAME, root, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])))
            if sim:  # the simulated robot's tree: its fixed joints, and world → sim/root for a fixed base
                if not snv and root != WORLD_FRAME:
                    tfs.append(_tf(s0, WORLD_FRAME, sim_frame(root), np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])))
                tfs += _static_tfs(s0, s_static, sim_frame)
            w.write(TOPIC_TF_STATIC, {"transforms": tfs}, start)
        header0 = {"stamp": s0, "frame_id": WORLD_FRAME}
        points = [{"positions": traj.xi[i, nv:].tolist(), "velocities": traj.xi_dot[i, nv:].tolist(),
                   "accelerations": traj.xi_ddot[i, nv:].tolist(), "effort": [],
                   "time_from_start": _duration(float(traj.t[i]))} for i in range(len(traj.t))]
        w.write(TOPIC_ARM_TRAJECTORY, {"header": header0, "joint_names": arm, "points": points}, start)
        if nv:
            quat = rpy_to_quat(traj.xi[:, 3:6])
            om, al = rpy_rates_to_omega(traj.xi[:, 3:6], traj.xi_dot[:, 3:6], traj.xi_ddot[:, 3:6])
            vpts = [{"transforms": [{"translation": dict(zip("xyz", traj.xi[i, :3].tolist())),
                                     "rotation": dict(zip("xyzw", quat[i].tolist()))}],
                     "velocities": [{"linear": dict(zip("xyz", traj.xi_dot[i, :3].tolist())),
                                     "angular": dict(zip("xyz", om[i].tolist()))}],
                     "accelerations": [{"linear": dict(zip("xyz", traj.xi_ddot[i, :3].tolist())),
                                        "angular": dict(zip("xyz", al[i].tolist()))}],
                     "time_from_start": _duration(float(traj.t[i]))} for i in range(len(traj.t))]
            w.write(TOPIC_VEHICLE_TRAJECTORY, {"header": header0, "joint_names": [root], "points": vpts}, start)

        # the streams, at every resampled instant
        if TOPIC_CONTACT_MARKERS in streams:
            tool = tool_poses(frames, traj)
            disk_quat = (Rotation.from_matrix(tool[:, :3, :3]) * _Z_TO_X).as_quat()
        na = len(arm)
        clock = StreamTemplate(w.encoder(TOPIC_CLOCK), lambda sec, nsec, f, shape: {
            "clock": {"sec": sec, "nanosec": nsec}})
        joints = StreamTemplate(w.encoder(TOPIC_JOINT_STATES), lambda sec, nsec, f, shape: {
            "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""}, "name": arm,
            "position": f[:na].tolist(), "velocity": f[na:].tolist(), "effort": []})
        links = ([(WORLD_FRAME, root)] if nv else []) + [(j.parent, j.child) for j in moving]
        tf_stream = _tf_template(w, TOPIC_TF, links)
        if TOPIC_CONTACT_MARKERS in streams:
            markers = StreamTemplate(w.encoder(TOPIC_CONTACT_MARKERS), lambda sec, nsec, f, shape: contact_markers(
                {"sec": sec, "nanosec": nsec}, None, None, None, shape, frames.tool_radius_m, points=f))
            marker_f = marker_numbers(tool[:, :3, 3], tool[:, :3, 0], disk_quat)
        tf_f = _tf_numbers(traj.xi_u, nv, arm, moving)
        js_f = np.concatenate([traj.xi_u[:, nv:], traj.xi_dot_u[:, nv:]], axis=1)
        log_ns = [start + int(round(t * 1e9)) for t in traj.t_u.tolist()]
        sec = np.array([ns // 1_000_000_000 for ns in log_ns], dtype=np.int64)
        nsec = np.array([ns % 1_000_000_000 for ns in log_ns], dtype=np.int64)
        contact_u = [bool(c) for c in traj.contact_u.tolist()]
        none = [None] * len(log_ns)
        encoded = {TOPIC_CLOCK: clock.encode_all(sec, nsec, np.zeros((len(log_ns), 0)), none),
                   TOPIC_JOINT_STATES: joints.encode_all(sec, nsec, js_f, none)}
        if TOPIC_TF in w.channels:
            encoded[TOPIC_TF] = tf_stream.encode_all(sec, nsec, tf_f, none)
        bool_cdr = {c: w.encoder(TOPIC_CONTACT)({"data": c}) for c in (False, True)}  # two messages, no stamp
        encoded[TOPIC_CONTACT] = [bool_cdr[c] for c in contact_u]
        if TOPIC_CONTACT_MARKERS in w.channels:
            encoded[TOPIC_CONTACT_MARKERS] = markers.encode_all(sec, nsec, marker_f, contact_u)
        order = [tp for tp in (TOPIC_CLOCK, TOPIC_JOINT_STATES, TOPIC_TF, TOPIC_CONTACT, TOPIC_CONTACT_MARKERS)
                 if tp in encoded]
        # per-instant groups of each source, merged by log time (stable: the trajectory's first at equal times)
        sources = [((ns, order, encoded, k) for k, ns in enumerate(log_ns))]
        if sim:
            sim_ns, sim_encoded = _encode_sim(w, simulation, start, snv, sarm, sa, root, s_moving, s_links,
                                              frames.tool_frame if frames else "")
            sim_order = [tp for tp in SIM_TOPICS if tp in sim_encoded]
            perm = np.argsort(sim_ns, kind="stable").tolist()  # its own instants in time order
            sim_list = sim_ns.tolist()
            sources.append((sim_list[k], sim_order, sim_encoded, k) for k in perm)
        tops, datas, times = [], [], []
        for ns, topics, enc, k in heapq.merge(*sources, key=lambda group: group[0]):
            for topic in topics:
                tops.append(topic)
                datas.append(enc[topic][k])
                times.append(ns)
        w.write_many(tops, datas, times)
        for name, record in (metadata or {}).items():
            w.w.add_metadata(name, {str(k): str(v) for k, v in record.items()})
        w.finish()
    return path


def _encode_sim(w: _Writer, simulation: Simulation, start: int, nv: int, arm: list[str], a: dict[str, np.ndarray],
                root: str, moving: list[Any], links: list[tuple[str, str]],
                tool_frame: str) -> tuple[np.ndarray, dict[str, list[bytes]]]:
    """Log times (K,) [ns] and CDR bytes {topic: [K messages]} of the simulation's streams (those
    of ``w``'s channels), each instant's stamp = its log time = ``start`` + t."""
    t, K, na = a["t"], len(a["t"]), len(arm)
    log_ns = start + np.round(t * 1e9).astype(np.int64)
    sec, nsec = log_ns // 1_000_000_000, log_ns % 1_000_000_000
    none = [None] * K
    encoded: dict[str, list[bytes]] = {}
    joints = StreamTemplate(w.encoder(TOPIC_SIM_JOINT_STATES), lambda sec, nsec, f, shape: {
        "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""}, "name": arm,
        "position": f[:na].tolist(), "velocity": f[na:2 * na].tolist(), "effort": f[2 * na:].tolist()})
    encoded[TOPIC_SIM_JOINT_STATES] = joints.encode_all(
        sec, nsec, np.concatenate([a["xi"][:, nv:], a["xi_dot"][:, nv:], a["joint_effort"]], axis=1), none)
    if TOPIC_SIM_TF in w.channels:
        encoded[TOPIC_SIM_TF] = _tf_template(w, TOPIC_SIM_TF, links).encode_all(
            sec, nsec, _tf_numbers(a["xi"], nv, arm, moving), none)

    def wrenches(topic: str, frame: str, F: np.ndarray) -> list[bytes]:  # F (K, 6): force, torque
        stream = StreamTemplate(w.encoder(topic), lambda sec, nsec, f, shape: {
            "header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": shape},
            "wrench": {"force": dict(zip("xyz", f[:3].tolist())), "torque": dict(zip("xyz", f[3:6].tolist()))}})
        return stream.encode_all(sec, nsec, F, [frame] * K)

    if TOPIC_SIM_WRENCH in w.channels:  # the thrusters' body wrench, in the vehicle frame
        encoded[TOPIC_SIM_WRENCH] = wrenches(
            TOPIC_SIM_WRENCH, sim_frame(str(getattr(simulation, "vehicle_frame", "") or root)), a["wrench"])
    force = np.zeros((K, 6))
    force[:, 0] = a["normal_force_n"]  # along the tool's x, the disk axis toward the surface
    encoded[TOPIC_SIM_CONTACT_FORCE] = wrenches(
        TOPIC_SIM_CONTACT_FORCE, sim_frame(str(getattr(simulation, "tool_frame", "") or tool_frame)), force)
    return log_ns, encoded
