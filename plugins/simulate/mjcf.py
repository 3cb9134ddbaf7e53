"""The MuJoCo model of a plan: the exported robot under water among the scene's meshes.

Built with MuJoCo's own URDF importer and its model-editing API (``mujoco.MjSpec``):

* **Robot.** The exported URDF (``scene/robot.urdf``): its ``<collision>`` primitives are the
  bodies that collide, visuals are dropped, fixed links are kept as bodies (the tool frame
  stays a body of its own). A floating base gets a free joint. Masses come from
  ``link_masses_kg`` (spread over a link's geoms by volume, so the inertia follows the
  geometry); a link not named there keeps what MuJoCo derives (the URDF's ``<inertial>``, or
  its geoms at water density: a neutrally buoyant solid).
* **Water.** ``density`` 1025 kg/m³ and ``viscosity`` of sea water drive MuJoCo's fluid forces:
  ``fluid_model = inertia`` (each body's equivalent-inertia box: quadratic and viscous drag) or
  ``ellipsoid`` (per geom: drag, added mass, lift). Buoyancy is MuJoCo's gravity compensation,
  ``gravcomp = buoyancy_ratio`` on every robot body (1 = neutral; it acts at each body's centre
  of mass, so there is no restoring moment: the controller holds the attitude). A constant
  water current is MuJoCo's ``wind`` (the velocity of the medium), ``current_m_s``.
* **Actuators.** The vehicle's thrusters are six motors on a site at the vehicle frame's
  origin, one per axis of the body wrench (force x y z [N], torque x y z [N·m]), saturated at
  ``thrust_max_n`` / ``torque_max_nm``; every arm joint has a motor saturated at the URDF's
  ``effort`` limit, with the motor's reflected inertia (``joint_armature_kgm2``) and viscous
  friction (``joint_damping_nms``).
* **Tool face.** The URDF's tool body starts ``tool_face_gap_m`` behind the contact plane
  (``robot/uvms``: the compliant cleaning face in front of it is not part of the rigid body).
  Here that face is a soft disk of radius r_t from the contact plane back to the body, with
  contact stiffness ``face_stiffness_n_m`` and damping ``face_damping_ns_m``: the one geom of the
  robot allowed to touch a cleaned surface.
* **Scene.** Surfaces and obstacles are static geoms, each mesh cut into convex pieces
  (``decompose.py``). Robot geoms collide with scene geoms only (self-collision is the
  verifier's, on the exact URDF bodies).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.plugins.simulate.decompose import convex_pieces

SEA_WATER_DENSITY = 1025.0  # kg/m³
SEA_WATER_VISCOSITY = 1.08e-3  # Pa·s at 20 °C
TOOL_FACE_GEOM = "tool_face"
THRUST_SITE = "thrusters"
AXES = ("x", "y", "z")

# contype / conaffinity: robot geoms collide with scene geoms, neither with its own kind
_ROBOT_BITS = (1, 2)
_SCENE_BITS = (2, 1)


@dataclass
class ModelIndex:
    """Where things are in the compiled model (ids and addresses)."""

    floating: bool
    free_qpos: int  # qpos address of the free joint (−1 for a fixed base)
    arm_qpos: list[int]
    arm_dof: list[int]
    thrust_act: list[int]  # 6 actuator ids (empty for a fixed base)
    joint_act: list[int]
    vehicle_body: int
    tool_body: int
    tool_face_geom: int
    robot_geoms: set[int] = field(default_factory=set)
    surface_geoms: dict[int, str] = field(default_factory=dict)  # geom id → mesh name: all of it a cleaned surface
    obstacle_geoms: dict[int, str] = field(default_factory=dict)  # geom id → mesh name: none of it
    mixed_geoms: dict[int, str] = field(default_factory=dict)  # geom id → mesh name: part of it (decided per contact)
    effort_limit: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (m,) [N·m]


def _urdf_for_mujoco(urdf: str) -> str:
    """The URDF with MuJoCo's compiler options: keep fixed links as bodies, drop visuals."""
    opts = '<mujoco><compiler fusestatic="false" discardvisual="true" strippath="false"/></mujoco>'
    text, n = re.subn(r"(<robot\b[^>]*>)", r"\1" + opts, urdf, count=1)
    if n != 1:
        raise InputError("simulate: the robot's URDF has no <robot> element")
    return text


def _geom_volume(g: Any) -> float:
    import mujoco

    s = np.asarray(g.size, float)
    t = g.type
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return float(8 * s[0] * s[1] * s[2])
    if t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return float(np.pi * s[0] ** 2 * 2 * s[1])
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(4 / 3 * np.pi * s[0] ** 3)
    if t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return float(np.pi * s[0] ** 2 * (2 * s[1] + 4 / 3 * s[0]))
    return 0.0


def _tree_bodies(body: Any) -> list[Any]:
    out = [body]
    for child in body.bodies:
        out.extend(_tree_bodies(child))
    return out


def build_model(robot: Any, surfaces: Any, obstacles: Any, p: Any,
                on_surface: Any = None) -> tuple[Any, Any, ModelIndex]:
    """(MjSpec, compiled MjModel, ModelIndex) of ``robot`` (a RobotSpec) among the
    ``surfaces`` (SurfaceSet) and ``obstacles`` (ObstacleSet), with the params ``p``
    (``mujoco_sim.MujocoParams``); ``on_surface``: the surfaces' ``SurfaceDistance`` if the
    caller has one (it is built otherwise)."""
    import mujoco

    try:
        spec = mujoco.MjSpec.from_string(_urdf_for_mujoco(robot.urdf))
    except ValueError as exc:
        raise InputError(f"simulate: MuJoCo cannot load the robot's URDF: {exc}") from None
    spec.modelname = "propcover_simulation"
    spec.option.timestep = float(p.timestep_s)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.density = SEA_WATER_DENSITY
    spec.option.viscosity = SEA_WATER_VISCOSITY
    spec.option.wind = np.asarray(p.current_m_s, float)
    spec.option.gravity = np.array([0.0, 0.0, -9.81])

    root = spec.body(robot.vehicle_frame)
    if root is None:
        raise InputError(f"simulate: the URDF has no link {robot.vehicle_frame!r} (the vehicle frame)")
    tool = spec.body(robot.tool_frame)
    if tool is None:
        raise InputError(f"simulate: the URDF has no link {robot.tool_frame!r} (the tool frame)")
    bodies = _tree_bodies(root)
    masses = dict(p.link_masses_kg or {})
    unknown = sorted(set(masses) - {b.name for b in bodies})
    if unknown:
        raise InputError(f"simulate.link_masses_kg names links the URDF does not have: {unknown}")
    for b in bodies:
        b.gravcomp = float(p.buoyancy_ratio)
        geoms = list(b.geoms)
        for g in geoms:
            g.contype, g.conaffinity = _ROBOT_BITS
            g.density = SEA_WATER_DENSITY
            g.fluid_ellipsoid = 1.0 if p.fluid_model == "ellipsoid" else 0.0
        if b.name in masses:
            vols = np.array([_geom_volume(g) for g in geoms])
            if not len(geoms) or vols.sum() <= 0:
                raise InputError(f"simulate.link_masses_kg[{b.name!r}]: the link has no collision volume to carry it")
            for g, v in zip(geoms, vols):
                g.mass = float(masses[b.name]) * float(v / vols.sum())
    if robot.floating_base:
        root.add_freejoint(name="vehicle")
        root.add_site(name=THRUST_SITE, pos=[0.0, 0.0, 0.0])
    # the compliant cleaning face: a soft disk from the contact plane back to the rigid body
    gap = float(p.tool_face_gap_m)
    tool.add_geom(name=TOOL_FACE_GEOM, type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[float(robot.tool_radius_m), gap / 2, 0.0], pos=[-gap / 2, 0.0, 0.0],
                  quat=[np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0], mass=1e-3,
                  contype=_ROBOT_BITS[0], conaffinity=_ROBOT_BITS[1], condim=3,
                  friction=[float(p.face_friction), 0.005, 0.0001],
                  solref=[-float(p.face_stiffness_n_m), -float(p.face_damping_ns_m)],
                  rgba=[0.2, 0.8, 0.3, 0.6])
    # arm motors
    arm = list(robot.dof_names[6 if robot.floating_base else 0:])
    for name in arm:
        j = spec.joint(name)
        if j is None:
            raise InputError(f"simulate: the URDF has no joint {name!r} (a DOF of ξ)")
        j.armature = float(p.joint_armature_kgm2)
        damping = np.zeros(np.shape(j.damping))  # MuJoCo 4: [linear, …] coefficients
        damping.reshape(-1)[0] = float(p.joint_damping_nms)
        j.damping = damping
        lim = float(j.actfrcrange[1]) if j.actfrclimited else 0.0
        lim = lim if lim > 0 else float(p.joint_effort_default_nm)
        a = spec.add_actuator(name=f"motor_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_motor()
        a.ctrllimited = True
        a.ctrlrange = [-lim, lim]
    if robot.floating_base:
        for k in range(6):
            gear = [0.0] * 6
            gear[k] = 1.0
            lim = float(p.thrust_max_n[k] if k < 3 else p.torque_max_nm[k - 3])
            a = spec.add_actuator(name=f"thrust_{'f' if k < 3 else 't'}{AXES[k % 3]}", target=THRUST_SITE,
                                  trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
            a.set_to_motor()
            a.ctrllimited = True
            a.ctrlrange = [-lim, lim]
    # the scene: static convex pieces of the obstacles, and of any surface that is not part of one
    names: dict[str, tuple[str, str]] = {}
    for kind, name, piece in scene_pieces(surfaces, obstacles, float(p.scene_cell_m), on_surface):
        gname = f"{kind}_{len(names)}"
        spec.add_mesh(name=gname, uservert=piece.vertices.reshape(-1).tolist(),
                      userface=piece.faces.reshape(-1).tolist())
        spec.worldbody.add_geom(name=gname, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=gname,
                                contype=_SCENE_BITS[0], conaffinity=_SCENE_BITS[1],
                                rgba=[0.5, 0.5, 0.55, 1.0] if kind == "obstacle" else [0.85, 0.65, 0.2, 1.0],
                                friction=[float(p.face_friction), 0.005, 0.0001])
        names[gname] = (kind, name)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise InputError(f"simulate: MuJoCo cannot compile the model: {exc}") from None
    return spec, model, _index(model, robot, arm, names)


SAME_SURFACE_M = 1e-3  # a face within this of a cleaned surface is part of it [m]
CONTACT_BAND_M = 5e-3  # a contact point within this of a cleaned surface is on it [m]


def surface_distance(meshes: Any) -> Any:
    """Distances to ``meshes`` (a SurfaceSet or ObstacleSet; ``contact.surface.SurfaceDistance``,
    5 cm reach): which scene pieces lie on the cleaned surfaces, which contacts of the tool face
    are on them, which surfaces an obstacle already holds."""
    from propcover.contact.surface import SurfaceDistance

    return SurfaceDistance(meshes, max_distance_m=0.05)


def scene_pieces(surfaces: Any, obstacles: Any, cell_m: float, on_surface: Any = None) -> list[tuple[str, str, Any]]:
    """(kind, mesh name, ConvexPiece) of the scene's static bodies.

    The obstacles are the solids (a blade's obstacle mesh is the watertight blade; its
    cleaned surface is part of that solid's boundary), so they are the bodies, once each. A
    piece is of kind ``surface`` (the tool face may touch it) when every face it was cut from
    lies on a cleaned surface, ``obstacle`` when none does, else ``mixed`` (a contact of the
    tool face with it counts as cleaning where the contact point is within
    ``CONTACT_BAND_M`` of a cleaned surface). A surface that no obstacle contains (a user
    scene whose obstacles leave it out) is added as ``surface`` pieces of its own.
    ``on_surface``: the surfaces' ``SurfaceDistance`` (:func:`surface_distance`), or None to build it.
    """
    on_surface = on_surface if on_surface is not None else surface_distance(surfaces)
    out: list[tuple[str, str, Any]] = []
    for name, V, F in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        V, F = np.asarray(V, float), np.asarray(F, np.int64)
        pieces = convex_pieces(V, F, cell_m)
        if not pieces:
            continue
        d = on_surface.query(V[F].mean(axis=1))[0] if len(surfaces.names) else np.full(len(F), np.inf)
        for piece in pieces:
            share = float(np.mean(d[piece.source] < SAME_SURFACE_M))
            kind = "surface" if share == 1.0 else "obstacle" if share == 0.0 else "mixed"
            out.append((kind, str(name), piece))
    in_obstacles = surface_distance(obstacles) if len(obstacles.names) else None
    for name, V, F in zip(surfaces.names, surfaces.vertices, surfaces.faces):
        V = np.asarray(V, float)
        if in_obstacles is not None and np.mean(in_obstacles.query(V)[0] < SAME_SURFACE_M) >= 0.9:
            continue
        out += [("surface", str(name), piece) for piece in convex_pieces(V, F, cell_m)]
    return out


def _index(model: Any, robot: Any, arm: list[str], scene: dict[str, tuple[str, str]]) -> ModelIndex:
    import mujoco

    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def aid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)

    vehicle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.vehicle_frame)
    idx = ModelIndex(
        floating=bool(robot.floating_base),
        free_qpos=int(model.jnt_qposadr[jid("vehicle")]) if robot.floating_base else -1,
        arm_qpos=[int(model.jnt_qposadr[jid(n)]) for n in arm],
        arm_dof=[int(model.jnt_dofadr[jid(n)]) for n in arm],
        thrust_act=[aid(f"thrust_{'f' if k < 3 else 't'}{AXES[k % 3]}") for k in range(6)] if robot.floating_base else [],
        joint_act=[aid(f"motor_{n}") for n in arm],
        vehicle_body=vehicle,
        tool_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.tool_frame),
        tool_face_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TOOL_FACE_GEOM),
    )
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name in scene:
            kind, mesh = scene[name]
            {"surface": idx.surface_geoms, "obstacle": idx.obstacle_geoms, "mixed": idx.mixed_geoms}[kind][g] = mesh
        elif model.geom_bodyid[g] != 0:
            idx.robot_geoms.add(g)
    idx.effort_limit = np.array([model.actuator_ctrlrange[a, 1] for a in idx.joint_act])
    return idx
