"""robot/urdf: any robot from the user's URDF file, through the same RobotSpec interface.

The user names the tool frame F_t (origin at the centre of the cleaning surface, x toward
the surface) and the vehicle frame F_v (whose x-axis and origin define the clearance of
eq. (2e); for a fixed-base arm, typically its base link). With ``floating_base`` the URDF
root link gets 6 free DOF (chart in ``chain.py``), limited by ``base_lower``/``base_upper``.
Joint limits come from the URDF unless overridden. Collision spheres P_R cover the URDF
``<collision>`` primitives (see ``spheres.py``), so the planner's clearance holds for the
URDF body. Leave the tool's contact face out of the collision geometry (it touches the
surface by design): the tool link's spheres reach at most ``tool_cover_bulge_m`` beyond
its collision primitives toward the contact plane (tool x), which needs boxes or cylinders
aligned with tool x, or spheres, on that link; or list the link in ``exclude_links`` and
give the tool body as ``extra_spheres``.
"""
from __future__ import annotations

import math
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.plugins.robot.common import RobotStage, check_workspace_padding, workspace_from_surfaces
from propcover.plugins.robot.chain import build_chain
from propcover.plugins.robot.self_collision import read_srdf_disabled, with_self_collision
from propcover.plugins.robot.spheres import FrontLimit, spheres_from_urdf
from propcover.plugins.robot.artifacts import RobotSpec


@dataclass
class URDFParams:
    """Any robot from its URDF: frames, limits, collision spheres, self-collision pairs."""

    urdf_path: str = param("", help="path of the robot's URDF file")
    tool_frame: str = param("tool_link", help="URDF link/frame of the tool frame F_t")
    vehicle_frame: str = param("base_link", help="URDF link/frame of the vehicle frame F_v")
    floating_base: bool = param(True, help="the root link is a free-floating vehicle (6 extra DOF)")
    base_lower: list[float] = param([-2.5, -2.5, -2.5, -0.7854, -0.7854, -2 * math.pi],
                                    help="floating base x, y, z [m], roll, pitch, yaw [rad] lower bounds")
    base_upper: list[float] = param([2.5, 2.5, 2.5, 0.7854, 0.7854, 2 * math.pi],
                                    help="floating base upper bounds")
    workspace_padding_m: float | None = param(None, help="floating base: if set, its x, y, z bounds are the "
                                                         "surfaces' bounding box padded by this on every side [m]; "
                                                         "null = base_lower / base_upper")
    base_vel: list[float] = param([0.1, 0.1, 0.1, 0.1, 0.1, 0.1], help="floating base velocity limits [m/s, rad/s]")
    base_acc: list[float] = param([0.05, 0.05, 0.05, 0.05, 0.05, 0.05],
                                  help="floating base acceleration limits [m/s², rad/s²]")
    joint_lower: list[float] = param([], help="joint lower limits overriding the URDF (empty: from the URDF)")
    joint_upper: list[float] = param([], help="joint upper limits overriding the URDF (empty: from the URDF)")
    joint_vel: list[float] = param([], help="joint velocity limits overriding the URDF (empty: from the URDF)")
    joint_acc: float = param(0.5, gt=0.0, help="joint acceleration limit, all joints [rad/s² | m/s²]")
    base_jerk: list[float] = param([0.5, 0.5, 0.5, 0.5, 0.5, 0.5],
                                   help="floating base jerk limits [m/s³, rad/s³] (10 × base_acc per s)")
    joint_jerk: float = param(5.0, gt=0.0, help="joint jerk limit, all joints [rad/s³ | m/s³] (10 × joint_acc per s)")
    continuous_range_rad: float = param(2 * math.pi, gt=0.0,
                                        help="continuous joints without override are limited to ± this")
    home: list[float] = param([], help="home ξ (empty: base at zero, joints mid-range)")
    sphere_cell_m: float = param(0.14, gt=0.0, help="with cover_tolerance_m = 0: max cell edge of the sphere cover of "
                                                    "boxes/meshes [m] (a box's spheres reach up to 0.87 × this past "
                                                    "its faces)")
    cover_tolerance_m: float = param(0.02, ge=0.0, help="the spheres covering a cylinder, box or mesh box reach at "
                                                        "most this far beyond it [m] (smaller: more spheres; 0 = one "
                                                        "sphere per cylinder slab, up to the radius past each end "
                                                        "cap, and per sphere_cell_m box cell)")
    exclude_links: list[str] = param([], help="links whose collision geometry is not in P_R")
    extra_spheres: list[dict] = param([], help="more spheres: [{frame, center: [x,y,z], radius}] [m]")
    tool_cover_bulge_m: float = param(0.003, gt=0.0,
                                      help="the tool link's spheres reach at most this far beyond its collision "
                                           "geometry toward the contact plane (tool x) [m]")
    tool_cover_sphere_radius_m: float = param(0.025, gt=0.0,
                                              help="largest sphere of the tool link's one-sided cover [m]")
    tool_radius_m: float = param(0.05, gt=0.0, help="r_t: radius of the cleaning disk [m]")
    d_safe_m: float = param(0.5, ge=0.0, help="vehicle-arm clearance of eq. (2e) [m] (floating base only)")
    self_collision: bool = param(True, help="the planner keeps non-adjacent links apart (sphere pairs); the "
                                            "verifier checks the URDF bodies exactly either way")
    srdf_path: str = param("", help="an SRDF whose <disable_collisions> pairs may touch (empty: none)")
    self_collision_disabled: list[list[str]] = param([], help="more link pairs that may touch: [[link_a, link_b], ...]")

    def validate(self, where: str) -> None:
        check_workspace_padding(self.workspace_padding_m, where)
        if self.workspace_padding_m is not None and not self.floating_base:
            raise ConfigError(f"{where}.workspace_padding_m = {self.workspace_padding_m}: it bounds a floating "
                              "base's position, and floating_base is false (leave it null for a fixed-base arm)")


def check_urdf_xml(urdf: str, label: str) -> None:
    """InputError unless ``urdf`` is well-formed XML with a ``<robot>`` root and named links.

    Python's parser first, so a broken file gets our one-line message with its line and
    column; urdfdom (inside pinocchio) would print its own lines to stderr before failing.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise InputError(f"robot URDF {label!r} is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise InputError(f"robot URDF {label!r}: the root element is <{root.tag}>, not <robot>")
    links = root.findall("link")
    if not links:
        raise InputError(f"robot URDF {label!r} has no <link> elements")
    unnamed = [i for i, link in enumerate(links) if not link.get("name")]
    if unnamed:
        raise InputError(f"robot URDF {label!r}: <link> number {unnamed[0] + 1} has no name")


@contextmanager
def _native_stderr() -> Iterator[list[str]]:
    """Capture what native code writes to file descriptor 2 (urdfdom prints its errors there);
    the text is in the yielded list once the block is left, for our own message."""
    sys.stderr.flush()
    saved = os.dup(2)
    out: list[str] = []
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode(errors="replace"))


def _urdfdom_errors(text: str) -> str:
    """``Failed to build tree: child link [b] of joint [j] not found`` from urdfdom's output."""
    errors = [ln.split(":", 1)[1].strip() for ln in (x.strip() for x in text.splitlines()) if ln.startswith("Error:")]
    return "; ".join(e for e in errors if e and e != "joint xml is not initialized correctly")


def _vec(name: str, values: list[float], k: int) -> np.ndarray:
    if len(values) != k:
        raise ConfigError(f"robot/urdf.{name} = {values!r}: expected {k} numbers")
    return np.array(values, dtype=float)


def build_urdf_spec(p: URDFParams, notes: list[str] | None = None) -> RobotSpec:
    """Read, validate and convert the user's URDF into a RobotSpec (InputError on bad input);
    what the user should know (self-collision pairs left out) is appended to ``notes``."""
    if not p.urdf_path:
        raise InputError("robot/urdf.urdf_path is empty: name the robot's URDF file")
    path = Path(p.urdf_path).expanduser()
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"robot URDF {str(path)!r} is unreadable: {exc.strerror or exc}") from None
    if not text.strip():
        raise InputError(f"robot URDF {str(path)!r} is empty")
    check_urdf_xml(text, str(path))
    try:
        with _native_stderr() as captured:
            chain = build_chain(text, p.floating_base)
    except InputError as exc:
        why = _urdfdom_errors("".join(captured))
        msg = f"pinocchio cannot build a model from the URDF: {why}" if why else str(exc)
        raise InputError(f"robot URDF {str(path)!r}: {msg}") from None
    if "".join(captured).strip():  # urdfdom's warnings about a URDF it did load: pass them on
        sys.stderr.write("".join(captured))
    m = chain.n - (6 if p.floating_base else 0)
    if m == 0 and not p.floating_base:
        raise InputError(f"robot URDF {str(path)!r} has no movable joints and a fixed base: nothing to plan")
    for role, name in (("tool_frame", p.tool_frame), ("vehicle_frame", p.vehicle_frame)):
        if name not in chain.frame_names:
            raise InputError(f"robot/urdf.{role} = {name!r} is not a frame of {str(path)!r}; "
                             f"its frames are: {sorted(set(chain.frame_names) - {'universe'})}")
    if p.floating_base and chain.frame_joint[chain.frame_id(p.vehicle_frame)] != 0:
        raise InputError(f"robot/urdf.vehicle_frame = {p.vehicle_frame!r} moves with a joint; with a floating "
                         f"base it must be fixed to the root link")
    lo = chain.joint_lower.copy()
    hi = chain.joint_upper.copy()
    cont = ~np.isfinite(lo) | ~np.isfinite(hi)
    lo[cont], hi[cont] = -p.continuous_range_rad, p.continuous_range_rad
    if p.joint_lower:
        lo = _vec("joint_lower", p.joint_lower, m)
    if p.joint_upper:
        hi = _vec("joint_upper", p.joint_upper, m)
    vel = _vec("joint_vel", p.joint_vel, m) if p.joint_vel else chain.joint_velocity.copy()
    names = chain.dof_names[-m:] if m else []
    for i in range(m):
        if not lo[i] < hi[i]:
            raise InputError(f"joint {names[i]!r}: lower limit {lo[i]} ≥ upper limit {hi[i]}; "
                             f"fix the URDF or set robot/urdf.joint_lower/joint_upper")
        if not vel[i] > 0:
            raise InputError(f"joint {names[i]!r} has no velocity limit in the URDF; set robot/urdf.joint_vel")
    if p.floating_base:
        blo, bhi = _vec("base_lower", p.base_lower, 6), _vec("base_upper", p.base_upper, 6)
        if np.any(blo >= bhi):
            raise ConfigError(f"robot/urdf: base_lower {p.base_lower} must be below base_upper {p.base_upper}")
        if not (-math.pi / 2 < blo[4] and bhi[4] < math.pi / 2):
            raise ConfigError("robot/urdf: pitch limits must lie inside (−π/2, π/2) (roll-pitch-yaw chart)")
        lower, upper = np.r_[blo, lo], np.r_[bhi, hi]
        vmax = np.r_[_vec("base_vel", p.base_vel, 6), vel]
        amax = np.r_[_vec("base_acc", p.base_acc, 6), np.full(m, p.joint_acc)]
        jmax = np.r_[_vec("base_jerk", p.base_jerk, 6), np.full(m, p.joint_jerk)]
    else:
        lower, upper, vmax, amax = lo, hi, vel, np.full(m, p.joint_acc)
        jmax = np.full(m, p.joint_jerk)
    if p.home:
        home = _vec("home", p.home, chain.n)
        bad = np.flatnonzero((home < lower) | (home > upper))
        if len(bad):
            i = int(bad[0])
            raise ConfigError(f"robot/urdf.home = {p.home}: {chain.dof_names[i]!r} = {home[i]:g} is outside its limits "
                              f"[{lower[i]:g}, {upper[i]:g}]" + (f" ({len(bad) - 1} more DOF outside theirs)" if len(bad) > 1
                                                                else ""))
    else:
        home = np.r_[np.zeros(6) if p.floating_base else np.zeros(0), (lo + hi) / 2]
        if p.floating_base:
            home[:6] = np.clip(0.0, lower[:6], upper[:6])
    if not p.tool_cover_sphere_radius_m > p.tool_cover_bulge_m:
        raise ConfigError(f"robot/urdf.tool_cover_sphere_radius_m = {p.tool_cover_sphere_radius_m} must exceed "
                          f"tool_cover_bulge_m = {p.tool_cover_bulge_m}")
    front = FrontLimit(p.tool_frame, p.tool_cover_bulge_m, p.tool_cover_sphere_radius_m)
    frames, centres, radii = spheres_from_urdf(text, p.sphere_cell_m, tuple(p.exclude_links), path.parent, front,
                                               p.cover_tolerance_m or None)
    for i, s in enumerate(p.extra_spheres):
        try:
            f, c, r = s["frame"], np.array(s["center"], dtype=float).reshape(3), float(s["radius"])
        except (KeyError, TypeError, ValueError):
            raise ConfigError(f"robot/urdf.extra_spheres[{i}] = {s!r}: needs frame, center [x,y,z], radius") from None
        if f not in chain.frame_names:
            raise InputError(f"robot/urdf.extra_spheres[{i}].frame = {f!r} is not a frame of the URDF; "
                             f"its frames are: {sorted(set(chain.frame_names) - {'universe'})}")
        if not r > 0:
            raise ConfigError(f"robot/urdf.extra_spheres[{i}].radius = {r} must be > 0")
        frames.append(f)
        centres = np.vstack([centres, c[None]])
        radii = np.r_[radii, r]
    if not frames:
        raise InputError(f"robot URDF {str(path)!r} has no <collision> geometry and no extra_spheres: "
                         f"collision checking would see nothing")
    for f in set(frames):
        chain.frame_id(f)
    spec = RobotSpec(
        urdf=text, tool_frame=p.tool_frame, vehicle_frame=p.vehicle_frame, floating_base=p.floating_base,
        dof_names=chain.dof_names, pos_lower=lower, pos_upper=upper, vel_max=vmax, acc_max=amax, home=home,
        sphere_frame=list(frames), sphere_center=np.asarray(centres, dtype=float),
        sphere_radius=np.asarray(radii, dtype=float), tool_radius_m=float(p.tool_radius_m), d_safe_m=float(p.d_safe_m),
        jerk_max=jmax,
    )
    disabled = [list(x) for x in p.self_collision_disabled]
    if p.srdf_path:
        disabled += read_srdf_disabled(p.srdf_path)
    spec, msgs = with_self_collision(spec, p.self_collision, disabled, [str(path.parent)])
    if notes is not None:
        notes.extend(msgs)
    return spec


@register
class URDFRobot(RobotStage):
    """A robot from the user's URDF file (fixed or floating base)."""

    name = "urdf"
    version = "2"
    Params = URDFParams
    description = "robot from a user URDF: tool/vehicle frames, limits, collision spheres"

    def input_files(self):
        """The URDF's content is part of the cache key (mesh files it names are not: rename
        or bump them when you edit one)."""
        return [Path(x) for x in (self.params.urdf_path, self.params.srdf_path) if x]

    def validate(self) -> None:
        """Read and check the URDF (XML, frames, limits, collision geometry) before any node
        is computed (the runner's validation pass)."""
        build_urdf_spec(self.params)

    def run(self, inputs, ctx):
        notes: list[str] = []
        spec = build_urdf_spec(self.params, notes)
        spec, box = workspace_from_surfaces(spec, inputs["surfaces"], self.params.workspace_padding_m)
        for msg in notes + ([box] if box else []):
            ctx.note(msg)
        return {"robot": spec}

