"""Closed-loop execution of a planned trajectory in MuJoCo: reference, controller, metrics.

Coordinates. The plan's chart is ξ = [x y z roll pitch yaw q…] (R = R_z R_y R_x); MuJoCo's
free joint has qpos = [p, quaternion w x y z], qvel = [ṗ (world), ω (body frame)]. The
reference is converted once (``chart_to_mujoco``: ω = E(ρ)ρ̇, and the body angular
acceleration is Rᵀα since d(Rᵀω)/dt = Rᵀω̇ for ω in the world frame).

Errors, in MuJoCo's generalized velocity coordinates: e = [p_ref − p (world),
vee(skew(Rᵀ R_ref)) (body, the geometric attitude error, |e| = sin of the angle), q_ref − q];
ė = [ṗ_ref − ṗ, Rᵀ R_ref ω_ref − ω, q̇_ref − q̇].

Controllers (``controller``):

* ``pid`` (the paper's, on ξ): τ = K_p e + K_d ė + K_i ∫e with diagonal gains tuned once from
  the model: for DOF i with inertia M_ii (the mass matrix's diagonal at the start state, the
  vehicle's rows include the arm it carries), bandwidth ω_i and damping ratio ζ:
  K_p = M_ii ω_i², K_d = 2ζ M_ii ω_i, K_i = K_p ω_i · ``integral_ratio`` (the integral is
  clamped so K_i ∫e stays within ``integral_limit`` of the actuator's limit).
* ``computed_torque``: τ = M(q)(q̈_ref + ω² e + 2ζω ė + ω²·ω·ratio ∫e) + c(q, q̇) − τ_passive
  (Coriolis, gravity and buoyancy and joint friction from MuJoCo's own model: the
  trajectory's accelerations fed forward through the rigid-body dynamics). The fluid forces
  are left out of τ_passive: drag and the current are the disturbance the feedback rejects,
  not something a vehicle's controller knows.

On contact segments both add the commanded normal force along the tool axis, Jᵀ(F_n σ_t), at
the contact plane's centre. The generalized force is mapped to the actuators (thrusters:
body force Rᵀ τ_lin and torque τ_ang; arm motors: τ_q) and saturated at their limits.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import numpy as np
from scipy.spatial.transform import Rotation

from propcover.plugins.robot.chain import rpy_matrix
from propcover.plugins.simulate.mjcf import ModelIndex


@dataclass
class Reference:
    """The planned motion at the control instants, in MuJoCo's coordinates."""

    t: np.ndarray  # (K,) [s]
    xi: np.ndarray  # (K, n) the chart
    contact: np.ndarray  # (K,) bool: on a contact segment
    pos: np.ndarray  # (K, 3) vehicle position (floating base)
    R: np.ndarray  # (K, 3, 3) vehicle attitude
    quat: np.ndarray  # (K, 4) w x y z
    vel: np.ndarray  # (K, 3) world
    omega_b: np.ndarray  # (K, 3) body frame
    acc: np.ndarray  # (K, 3) world
    alpha_b: np.ndarray  # (K, 3) body frame
    q: np.ndarray  # (K, m) arm
    qd: np.ndarray
    qdd: np.ndarray


def reference(traj: Any, t: np.ndarray) -> Reference:
    """The trajectory at times ``t`` (linear interpolation of its uniform copy, which is
    sampled at ``traj.rate_hz``), converted to MuJoCo's coordinates."""
    tu = np.asarray(traj.t_u, float)

    def interp(A: np.ndarray) -> np.ndarray:
        A = np.asarray(A, float)
        return np.stack([np.interp(t, tu, A[:, j]) for j in range(A.shape[1])], axis=1) if A.shape[1] else \
            np.zeros((len(t), 0))

    xi, xd, xdd = interp(traj.xi_u), interp(traj.xi_dot_u), interp(traj.xi_ddot_u)
    idx = np.clip(np.searchsorted(tu, t, side="right") - 1, 0, len(tu) - 1)
    contact = np.asarray(traj.contact_u, bool)[idx]
    K = len(t)
    nv = 6 if traj.floating_base else 0
    if nv:
        R = rpy_matrix(xi[:, 3:6])
        quat = Rotation.from_matrix(R).as_quat()[:, [3, 0, 1, 2]]
        from propcover.export.ros2_bag import rpy_rates_to_omega  # ω = E ρ̇, α = E ρ̈ + Ė ρ̇

        om, al = rpy_rates_to_omega(xi[:, 3:6], xd[:, 3:6], xdd[:, 3:6])
        omega_b = np.einsum("kji,kj->ki", R, om)
        alpha_b = np.einsum("kji,kj->ki", R, al)
        pos, vel, acc = xi[:, :3], xd[:, :3], xdd[:, :3]
    else:
        R = np.tile(np.eye(3), (K, 1, 1))
        quat = np.tile([1.0, 0, 0, 0], (K, 1))
        omega_b = alpha_b = pos = vel = acc = np.zeros((K, 3))
    return Reference(t=t, xi=xi, contact=contact, pos=pos, R=R, quat=quat, vel=vel, omega_b=omega_b, acc=acc,
                     alpha_b=alpha_b, q=xi[:, nv:], qd=xd[:, nv:], qdd=xdd[:, nv:])


def chart_of(R: np.ndarray, yaw_near: float) -> np.ndarray:
    """(roll, pitch, yaw) of R = R_z R_y R_x, yaw taken within π of ``yaw_near`` (the chart's
    yaw is unwrapped, ±2π)."""
    roll = np.arctan2(R[2, 1], R[2, 2])
    pitch = -np.arcsin(np.clip(R[2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[1, 0], R[0, 0])
    yaw += 2 * np.pi * np.round((yaw_near - yaw) / (2 * np.pi))
    return np.array([roll, pitch, yaw])


def rpy_rates(rpy: np.ndarray, omega_world: np.ndarray) -> np.ndarray:
    """ρ̇ = E(ρ)⁻¹ ω for R = R_z R_y R_x (regular for |pitch| < π/2)."""
    from propcover.plugins.robot.chain import rpy_rate_axes

    E = rpy_rate_axes(rpy[None])[0].T  # columns: world axes of roll, pitch, yaw rates
    return np.linalg.solve(E, omega_world)


@dataclass
class Gains:
    """Diagonal controller gains per generalized velocity coordinate (see module doc)."""

    kp: np.ndarray
    kd: np.ndarray
    ki: np.ndarray
    i_limit: np.ndarray  # clamp of |∫e| per coordinate


@dataclass
class Recorder:
    """What the loop keeps at the output rate and the running totals of the metrics."""

    rows: dict[str, list] = field(default_factory=lambda: {k: [] for k in (
        "t", "xi", "xi_dot", "tool_p", "tool_axis", "in_contact", "normal_force_n", "wrench", "joint_effort")})
    contact_steps: int = 0  # control steps on planned contact segments
    touching_steps: int = 0  # ... of them with the tool face on a cleaned surface
    force_sum: float = 0.0
    force_max: float = 0.0
    saturated_steps: int = 0
    steps: int = 0
    peak_thrust: np.ndarray = field(default_factory=lambda: np.zeros(6))
    peak_effort: np.ndarray | None = None
    obstacle: dict[tuple[str, str], dict] = field(default_factory=dict)


def horizon_s(trajectory_s: float, duration_s: float) -> float:
    """The simulated time [s]: the first ``duration_s`` of a trajectory of ``trajectory_s`` (0: all of it)."""
    return float(trajectory_s) if not duration_s else min(float(duration_s), float(trajectory_s))


def record_every(rate_hz: float, dt: float) -> int:
    """Control steps between recorded samples: the recorded rate is 1 / (this · dt), the nearest
    to ``rate_hz`` the timestep allows."""
    return max(1, int(round(1.0 / (float(rate_hz) * dt))))


CHUNK_S = 1.0  # the loop reports progress once per this much simulated time [s]


def simulate(model: Any, idx: ModelIndex, traj: Any, robot: Any, p: Any,
             track: Callable[[Iterable[int], int], Iterable[int]] | None = None,
             on_surface: Callable[[np.ndarray], bool] | None = None) -> tuple[Recorder, Reference, dict]:
    """Run the closed loop over [0, horizon] (``p.duration_s``, 0 = the whole trajectory);
    returns the recorded samples, the reference at the control instants and the gains used.
    ``track(chunks, total)`` wraps the loop over one-second chunks (a progress bar);
    ``on_surface(point)`` decides whether a contact of the tool face with a ``mixed`` piece of the
    scene (``mjcf.scene_pieces``) is on a cleaned surface (None: it is not)."""
    import mujoco

    dt = float(model.opt.timestep)
    T = horizon_s(traj.duration_s, p.duration_s)
    n_steps = int(np.floor(T / dt + 1e-9))
    t_ctrl = np.arange(n_steps + 1) * dt
    ref = reference(traj, t_ctrl)
    d = mujoco.MjData(model)
    nv, m = model.nv, len(idx.arm_dof)
    floating = idx.floating
    off = 6 if floating else 0

    def set_state(k: int) -> None:
        if floating:
            a = idx.free_qpos
            d.qpos[a:a + 3] = ref.pos[k]
            d.qpos[a + 3:a + 7] = ref.quat[k]
            d.qvel[0:3] = ref.vel[k]
            d.qvel[3:6] = ref.omega_b[k]
        d.qpos[idx.arm_qpos] = ref.q[k]
        d.qvel[idx.arm_dof] = ref.qd[k]

    set_state(0)
    mujoco.mj_forward(model, d)
    gains = tune_gains(model, d, idx, p)
    # generalized-coordinate slot of every controlled DOF: vehicle 0..5 (the free joint is first), arm dofs
    slots = np.array(list(range(6)) + idx.arm_dof if floating else idx.arm_dof)
    lo = np.array([model.actuator_ctrlrange[a, 0] for a in idx.thrust_act + idx.joint_act])
    hi = np.array([model.actuator_ctrlrange[a, 1] for a in idx.thrust_act + idx.joint_act])
    acts = np.array(idx.thrust_act + idx.joint_act, dtype=int)
    integ = np.zeros(len(slots))
    rec = Recorder(peak_effort=np.zeros(m))
    every = record_every(p.rate_hz, dt)
    jacp = np.zeros((3, nv))
    M = np.zeros((nv, nv))
    face = idx.tool_face_geom
    surface, obstacle, robot_geoms = idx.surface_geoms, idx.obstacle_geoms, idx.robot_geoms
    mixed = idx.mixed_geoms
    f6 = np.zeros(6)
    ct = p.controller == "computed_torque"
    Fn = float(p.contact_force_n)
    e = np.zeros(len(slots))
    ed = np.zeros(len(slots))
    tool = idx.tool_body
    body_name = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(model.nbody)]
    per = max(1, int(round(CHUNK_S / dt)))
    n_chunks = n_steps // per + 1
    chunks = range(n_chunks) if track is None else track(range(n_chunks), n_chunks)
    for k in (k for c in chunks for k in range(c * per, min((c + 1) * per, n_steps + 1))):
        # --- tracking errors in generalized coordinates
        if floating:
            a = idx.free_qpos
            R = d.xmat[idx.vehicle_body].reshape(3, 3)
            Re = R.T @ ref.R[k]
            e[0:3] = ref.pos[k] - d.qpos[a:a + 3]
            e[3:6] = 0.5 * np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
            ed[0:3] = ref.vel[k] - d.qvel[0:3]
            ed[3:6] = Re @ ref.omega_b[k] - d.qvel[3:6]
        e[off:] = ref.q[k] - d.qpos[idx.arm_qpos]
        ed[off:] = ref.qd[k] - d.qvel[idx.arm_dof]
        integ = np.clip(integ + e * dt, -gains.i_limit, gains.i_limit)
        if ct:
            qacc = np.zeros(nv)
            if floating:
                qacc[0:3], qacc[3:6] = ref.acc[k], ref.alpha_b[k]
            qacc[idx.arm_dof] = ref.qdd[k]
            qacc[slots] += gains.kp * e + gains.kd * ed + gains.ki * integ
            mujoco.mj_fullM(model, d, M)
            qfrc = M @ qacc + d.qfrc_bias - (d.qfrc_passive - d.qfrc_fluid)  # the water is not known to it
            tau = qfrc[slots]
        else:
            tau = gains.kp * e + gains.kd * ed + gains.ki * integ
        contact_seg = bool(ref.contact[k])
        if contact_seg and Fn > 0:
            sigma = d.xmat[tool].reshape(3, 3)[:, 0]
            mujoco.mj_jac(model, d, jacp, None, d.xpos[tool], tool)
            tau = tau + (jacp.T @ (Fn * sigma))[slots]
        # --- actuators: body wrench of the thrusters, joint torques; saturation
        u = tau.copy()
        if floating:
            R = d.xmat[idx.vehicle_body].reshape(3, 3)
            u[0:3] = R.T @ tau[0:3]
        uc = np.clip(u, lo, hi)
        if np.any(uc != u):
            rec.saturated_steps += 1
        d.ctrl[acts] = uc
        # --- contacts of the state at this instant
        touching, force = False, 0.0
        for i in range(d.ncon):
            g1, g2 = int(d.contact.geom1[i]), int(d.contact.geom2[i])
            if g2 in robot_geoms:
                g1, g2 = g2, g1
            if g1 not in robot_geoms:
                continue
            if g1 == face and (g2 in surface or (g2 in mixed and on_surface is not None
                                                 and on_surface(np.array(d.contact.pos[i])))):
                touching = True
                mujoco.mj_contactForce(model, d, i, f6)
                force += abs(float(f6[0]))
                continue
            scene = surface.get(g2) or obstacle.get(g2) or mixed.get(g2) or "?"
            b = body_name[model.geom_bodyid[g1]]
            key = (b if g1 != face else f"{b} (contact face)", scene)
            item = rec.obstacle.setdefault(key, {"robot": key[0], "scene": scene, "first_t_s": float(t_ctrl[k]),
                                                 "steps": 0, "max_depth_m": 0.0})
            item["steps"] += 1
            item["max_depth_m"] = max(item["max_depth_m"], float(-d.contact.dist[i]))
        if contact_seg:
            rec.contact_steps += 1
            rec.touching_steps += int(touching)
            rec.force_sum += force
            rec.force_max = max(rec.force_max, force)
        rec.steps += 1
        if floating:
            rec.peak_thrust = np.maximum(rec.peak_thrust, np.abs(uc[:6]))
        rec.peak_effort = np.maximum(rec.peak_effort, np.abs(uc[off:]))
        if k % every == 0:
            _record(rec, d, idx, ref, k, touching, force, uc, off)
        if k < n_steps:
            mujoco.mj_step(model, d)
    return rec, ref, {"kp": gains.kp.tolist(), "kd": gains.kd.tolist(), "ki": gains.ki.tolist(),
                      "coordinates": (["x", "y", "z", "rot_x_body", "rot_y_body", "rot_z_body"] if floating else [])
                      + list(robot.dof_names[off:])}


def _record(rec: Recorder, d: Any, idx: ModelIndex, ref: Reference, k: int, touching: bool, force: float,
            u: np.ndarray, off: int) -> None:
    r = rec.rows
    xi = np.empty(ref.xi.shape[1])
    xd = np.empty(ref.xi.shape[1])
    if idx.floating:
        a = idx.free_qpos
        R = d.xmat[idx.vehicle_body].reshape(3, 3)
        xi[:3] = d.qpos[a:a + 3]
        xi[3:6] = chart_of(R, float(ref.xi[k, 5]))
        xd[:3] = d.qvel[0:3]
        xd[3:6] = rpy_rates(xi[3:6], R @ d.qvel[3:6])
    xi[off:] = d.qpos[idx.arm_qpos]
    xd[off:] = d.qvel[idx.arm_dof]
    r["t"].append(float(ref.t[k]))
    r["xi"].append(xi)
    r["xi_dot"].append(xd)
    r["tool_p"].append(d.xpos[idx.tool_body].copy())
    r["tool_axis"].append(d.xmat[idx.tool_body].reshape(3, 3)[:, 0].copy())
    r["in_contact"].append(int(touching))
    r["normal_force_n"].append(force)
    r["wrench"].append(u[:6].copy() if idx.floating else np.zeros(6))
    r["joint_effort"].append(u[off:].copy())


def tune_gains(model: Any, d: Any, idx: ModelIndex, p: Any) -> Gains:
    """The controller's diagonal gains (module doc), from the mass matrix at the start state."""
    import mujoco

    nv = model.nv
    M = np.zeros((nv, nv))
    mujoco.mj_fullM(model, d, M)
    slots = list(range(6)) + idx.arm_dof if idx.floating else idx.arm_dof
    w = np.array(([2 * np.pi * p.vehicle_bandwidth_hz] * 6 if idx.floating else [])
                 + [2 * np.pi * p.arm_bandwidth_hz] * len(idx.arm_dof))
    inertia = np.ones(len(slots)) if p.controller == "computed_torque" else np.diag(M)[slots]
    kp = inertia * w ** 2
    kd = inertia * 2 * float(p.damping_ratio) * w
    ki = kp * w * float(p.integral_ratio)
    limits = np.array([model.actuator_ctrlrange[a, 1] for a in idx.thrust_act + idx.joint_act])
    scale = np.diag(M)[slots] if p.controller == "computed_torque" else np.ones(len(slots))
    with np.errstate(divide="ignore"):
        i_limit = np.where(ki > 0, float(p.integral_limit) * limits / np.maximum(ki * scale, 1e-12), 0.0)
    return Gains(kp=kp, kd=kd, ki=ki, i_limit=i_limit)
