"""simulate/mujoco: execute the verified trajectory in closed loop in MuJoCo (#25).

The paper validates its plans in Stonefish with a PID controller tracking the whole-body
trajectory; this stage does the same in MuJoCo: the exported URDF's bodies under water
(fluid drag, buoyancy, a water current), thrusters and arm motors with their limits, the
soft cleaning face in contact with the blades (``mjcf.py``), and a tracking controller
(``engine.py``). Its metrics say whether the plan can be *executed*: tracking error of the
tool, time the tool face is on the blade where the plan says contact, the normal force,
the area the disk actually swept, every contact of the robot's bodies with the scene, and
peak thrust / joint effort against their limits.

The simulation is deterministic (MuJoCo on one thread, no wall clock in the loop): the
same inputs give the same bytes. Its real-time factor is a note of the run, not an output.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage, StageContext
from propcover.plugins.robot.artifacts import RobotSpec
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.simulate.artifacts import Simulation
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.verify.artifacts import VerifyReport

#: robot/uvms link masses [kg] (assumed, documented in docs/stages/simulate.md): the VideoRay
#: Defender class hull ~9 kg, the folded second arm, the Reach Alpha 5 (~1 kg in air) by link,
#: and the cleaning tool (motor and disk)
UVMS_LINK_MASSES_KG = {"base_link": 9.0, "arm2_home": 0.8, "alpha_base_link": 0.34, "m2_1_1_link": 0.19,
                       "m2_link": 0.14, "m2_1_3_link": 0.19, "m1_link": 0.18, "tool_link": 0.5}


@dataclass
class MujocoParams:
    """simulate/mujoco: closed-loop execution of the trajectory in MuJoCo (docs/stages/simulate.md)."""

    controller: str = param("computed_torque", choices=("pid", "computed_torque"),
                            help="computed_torque = M(q)(q̈_ref + PID) + c − passive (not the water's forces): the trajectory's "
                                 "accelerations fed forward through MuJoCo's rigid-body dynamics (default: the decoupled pid loses the default scene's "
                                 "plan at a touch-down, docs/stages/simulate.md); pid = the paper's PID on ξ")
    duration_s: float = param(0.0, ge=0.0, help="simulate the first this many seconds of the trajectory; 0 = all of it")
    timestep_s: float = param(0.002, gt=0.0, le=0.01, help="physics and control step [s]")
    rate_hz: float = param(50.0, gt=0.0, help="rate of the recorded states (simulation.json, the bag, rerun) [Hz]")
    current_m_s: list[float] = param([0.0, 0.0, 0.0], help="constant water current (x, y, z) in the world [m/s]")
    fluid_model: str = param("inertia", choices=("inertia", "ellipsoid"),
                             help="MuJoCo fluid forces: inertia = each body's equivalent-inertia box (drag); "
                                  "ellipsoid = per geom (drag, added mass, lift)")
    buoyancy_ratio: float = param(1.0, ge=0.0, le=2.0, help="buoyancy / weight of every robot body (1 = neutral)")
    link_masses_kg: dict = param(UVMS_LINK_MASSES_KG, help="mass of URDF links [kg], spread over each link's "
                                                           "collision geoms by volume; {} = the URDF's <inertial> (or "
                                                           "its geoms at water density)")
    thrust_max_n: list[float] = param([60.0, 60.0, 60.0], help="thruster force limit along the vehicle's x, y, z [N]")
    torque_max_nm: list[float] = param([20.0, 20.0, 20.0], help="thruster torque limit about the vehicle's x, y, z [N·m] "
                                                                "(assumed; at 10 the default scene saturates 31 % of the time)")
    joint_effort_default_nm: float = param(9.0, gt=0.0, help="arm motor torque limit where the URDF states no effort [N·m]")
    joint_armature_kgm2: float = param(0.01, ge=0.0, help="reflected inertia of each arm motor [kg·m²]")
    joint_damping_nms: float = param(0.05, ge=0.0, help="viscous friction of each arm joint [N·m·s/rad]")
    vehicle_bandwidth_hz: float = param(2.0, gt=0.0, help="controller bandwidth of the vehicle's six DOFs [Hz]")
    arm_bandwidth_hz: float = param(5.0, gt=0.0, help="controller bandwidth of the arm joints [Hz]")
    damping_ratio: float = param(1.0, gt=0.0, help="controller damping ratio ζ")
    integral_ratio: float = param(0.1, ge=0.0, help="integral gain K_i = K_p · ω · this")
    integral_limit: float = param(0.3, ge=0.0, le=1.0, help="the integral term stays within this share of the "
                                                             "actuator's limit (anti-windup)")
    contact_force_n: float = param(5.0, ge=0.0, help="normal force commanded along the tool axis on contact segments [N]")
    tool_face_gap_m: float = param(0.01, gt=0.0, help="depth of the compliant cleaning face in front of the tool's "
                                                      "rigid body (robot/uvms tool_face_gap_m) [m]")
    face_stiffness_n_m: float = param(2000.0, gt=0.0, help="contact stiffness of the cleaning face [N/m]")
    face_damping_ns_m: float = param(40.0, ge=0.0, help="contact damping of the cleaning face [N·s/m]")
    face_friction: float = param(0.3, ge=0.0, help="sliding friction of the face on the blade (and of every contact)")
    scene_cell_m: float = param(0.03, gt=0.0, help="the scene's meshes are collided as the convex hulls of their "
                                                   "parts in cubes of this edge [m]")
    coverage_depth_m: float = param(0.01, gt=0.0, help="area swept: a surface point is under the disk when within "
                                                       "this of its plane (the verifier's coverage_depth_m) [m]")
    coverage_samples: int = param(20_000, ge=0, help="area-uniform surface points of the swept-area estimate "
                                                     "(the verifier's coverage_samples)")

    def validate(self, where: str) -> None:
        for name in ("current_m_s", "thrust_max_n", "torque_max_nm"):
            v = getattr(self, name)
            if len(v) != 3:
                raise ConfigError(f"{where}.{name} = {v!r}: expected 3 numbers")
        for name in ("thrust_max_n", "torque_max_nm"):
            if any(float(x) <= 0 for x in getattr(self, name)):
                raise ConfigError(f"{where}.{name} = {getattr(self, name)!r}: limits must be > 0")
        for link, m in dict(self.link_masses_kg).items():
            if not isinstance(m, (int, float)) or not float(m) > 0:
                raise ConfigError(f"{where}.link_masses_kg[{link!r}] = {m!r}: a mass must be a number > 0 [kg]")
        if self.rate_hz * self.timestep_s > 1.0:
            raise ConfigError(f"{where}.rate_hz = {self.rate_hz}: records cannot be denser than the timestep "
                              f"{self.timestep_s} s")


def simulation_metrics(rec: Any, tool_err: np.ndarray, ang_err: np.ndarray,
                       planned: np.ndarray, swept: float, idx: Any, p: MujocoParams, T: float) -> dict:
    """The simulation's metrics (``sim_*`` keys of metrics.json, docs/outputs.md)."""
    on = planned.astype(bool)
    limits_t = np.array(list(p.thrust_max_n) + list(p.torque_max_nm), float)
    rigid = [c for c in rec.obstacle.values() if not c["robot"].endswith("(contact face)")]
    face = [c for c in rec.obstacle.values() if c["robot"].endswith("(contact face)")]
    return {
        "sim_controller": p.controller,
        "sim_duration_s": float(T),
        "sim_current_m_s": [float(x) for x in p.current_m_s],
        "sim_tool_position_error_rms_cm": float(np.sqrt(np.mean(tool_err ** 2)) * 100),
        "sim_tool_position_error_max_cm": float(tool_err.max() * 100),
        "sim_tool_position_error_contact_rms_cm": float(np.sqrt(np.mean(tool_err[on] ** 2)) * 100) if on.any() else None,
        "sim_tool_orientation_error_rms_deg": float(np.degrees(np.sqrt(np.mean(ang_err ** 2)))),
        "sim_tool_orientation_error_max_deg": float(np.degrees(ang_err.max())),
        "sim_contact_time_share": float(rec.touching_steps / rec.contact_steps) if rec.contact_steps else None,
        "sim_normal_force_mean_n": float(rec.force_sum / rec.touching_steps) if rec.touching_steps else 0.0,
        "sim_normal_force_max_n": float(rec.force_max),
        "sim_area_coverage": float(swept),
        "sim_robot_obstacle_contacts": len(rigid),
        "sim_contact_face_obstacle_contacts": len(face),
        "sim_peak_thrust_ratio": float(np.max(rec.peak_thrust / limits_t)) if idx.floating else None,
        "sim_peak_joint_effort_ratio": float(np.max(rec.peak_effort / idx.effort_limit)) if len(idx.effort_limit) else None,
        "sim_saturated_share": float(rec.saturated_steps / max(rec.steps, 1)),
    }


@register
class MujocoSimulate(Stage):
    """Closed-loop execution of the trajectory in MuJoCo: hydrodynamics, thrusters, arm motors, tool contact."""

    family = "simulate"
    name = "mujoco"
    version = "1"
    Params = MujocoParams
    inputs = {"trajectory": Trajectory, "robot": RobotSpec, "surfaces": SurfaceSet, "obstacles": ObstacleSet,
              "report": VerifyReport}
    outputs = {"simulation": Simulation}
    description = "the trajectory executed in MuJoCo (water, thrusters, motors, soft tool contact), tracking metrics"

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        from propcover.plugins.robot.kinematics import Kinematics
        from propcover.plugins.simulate.engine import horizon_s, record_every, simulate
        from propcover.plugins.simulate.mjcf import CONTACT_BAND_M, build_model, surface_distance
        from propcover.plugins.verify.metrics import area_coverage

        traj: Trajectory = inputs["trajectory"]
        robot: RobotSpec = inputs["robot"]
        p = self.params
        if not inputs["report"].passed:
            raise InputError(f"simulate: the trajectory failed verification ({', '.join(inputs['report'].failed)}); "
                             "only a verified plan is executed")
        if list(traj.dof_names) != list(robot.dof_names):
            raise InputError(f"simulate: the trajectory's DOFs {traj.dof_names} are not the robot's {robot.dof_names}")
        surfaces = surface_distance(inputs["surfaces"])
        spec, model, idx = build_model(robot, inputs["surfaces"], inputs["obstacles"], p, surfaces)
        ctx.note(f"MuJoCo model: {model.nbody} bodies, {model.ngeom} geoms ({len(idx.surface_geoms)} surface, "
                 f"{len(idx.obstacle_geoms)} obstacle and {len(idx.mixed_geoms)} mixed pieces), {model.nu} actuators, timestep {model.opt.timestep} s")
        wall = time.perf_counter()
        T = horizon_s(traj.duration_s, p.duration_s)
        rec, ref, gains = simulate(model, idx, traj, robot, p,
                                   track=lambda it, n: ctx.track(it, total=n, desc="simulating (1 s chunks)"),
                                   on_surface=lambda x: bool(surfaces.query(x[None])[0][0] <= CONTACT_BAND_M))
        wall = time.perf_counter() - wall
        r = rec.rows
        t = np.asarray(r["t"], float)
        k = np.round(t / model.opt.timestep).astype(int)
        kin = Kinematics(robot)
        p_ref, axis_ref = (np.asarray(a, float).reshape(-1, 3) for a in kin.tool_pose(ref.xi[k]))
        tool_p = np.asarray(r["tool_p"], float)
        tool_axis = np.asarray(r["tool_axis"], float)
        tool_err = np.linalg.norm(tool_p - p_ref, axis=1)
        ang_err = np.arccos(np.clip(np.einsum("ij,ij->i", tool_axis, axis_ref), -1.0, 1.0))
        in_contact = np.asarray(r["in_contact"], np.int8)
        planned = ref.contact[k].astype(np.int8)
        h = in_contact.astype(bool)
        swept = area_coverage(inputs["surfaces"], tool_p[h], tool_axis[h], float(robot.tool_radius_m),
                              p.coverage_depth_m, p.coverage_samples, 0) if h.any() else 0.0
        metrics = simulation_metrics(rec, tool_err, ang_err, planned, swept, idx, p, T)
        metrics["sim_gains"] = gains
        sim = Simulation(
            method="mujoco", simulated=True, controller=p.controller, dof_names=list(traj.dof_names),
            floating_base=bool(traj.floating_base), vehicle_frame=robot.vehicle_frame, tool_frame=robot.tool_frame,
            rate_hz=float(1.0 / (model.opt.timestep * record_every(p.rate_hz, model.opt.timestep))),
            t=t, xi=np.asarray(r["xi"], float), xi_dot=np.asarray(r["xi_dot"], float), xi_ref=ref.xi[k],
            tool_p=tool_p, tool_axis=tool_axis, tool_p_ref=p_ref, tool_pos_err_m=tool_err, tool_ang_err_rad=ang_err,
            planned_contact=planned, in_contact=in_contact, normal_force_n=np.asarray(r["normal_force_n"], float),
            wrench=np.asarray(r["wrench"], float).reshape(-1, 6),
            joint_effort=np.asarray(r["joint_effort"], float).reshape(len(t), -1),
            obstacle_contacts=sorted(rec.obstacle.values(), key=lambda c: (c["first_t_s"], c["robot"], c["scene"])),
            metrics=metrics, model_xml=spec.to_xml(), urdf=robot.urdf)
        share = metrics["sim_contact_time_share"]
        ctx.note(f"simulated {T:.1f} s in {wall:.1f} s ({T / max(wall, 1e-9):.1f}× real time, {p.controller}): tool error "
                 f"RMS {metrics['sim_tool_position_error_rms_cm']:.2f} cm (max {metrics['sim_tool_position_error_max_cm']:.2f}), "
                 f"tool face on the blade {100 * share:.1f} % of contact time" if share is not None else
                 f"simulated {T:.1f} s in {wall:.1f} s; no contact segment in it")
        ctx.note(f"robot bodies touching the scene: {metrics['sim_robot_obstacle_contacts']} pairs; mean normal force "
                 f"{metrics['sim_normal_force_mean_n']:.2f} N; swept area {100 * swept:.1f} % of the surfaces")
        return {"simulation": sim}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        """The simulated robot (its URDF with every link renamed ``sim_<link>``, so it moves beside
        the planned one in playback) and the tracking error and contact force on ``sim_time``."""
        from propcover.plugins.simulate.export import log_simulation

        log_simulation(rec, path, outputs["simulation"])

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        """``simulation.json`` (metrics, contacts, gains, time series), ``simulation/model.xml`` (the
        MJCF) and ``plots/simulate_tracking.png``."""
        from propcover.plugins.simulate.export import write_simulation

        return write_simulation(outputs["simulation"], Path(folder))

    def finish(self, outputs: dict[str, Any], folder: Path, run: Any) -> str | None:
        """Add the ``sim_*`` metrics to metrics.json (written by verify) and summarise them."""
        from propcover.core.artifacts import atomic_write_bytes

        sim: Simulation = outputs["simulation"]
        path = Path(folder) / "metrics.json"
        if not sim.simulated or not path.is_file():
            return None
        doc = json.loads(path.read_text())
        doc.update({k: v for k, v in sim.metrics.items() if k != "sim_gains"})
        atomic_write_bytes(path, (json.dumps(doc, indent=2) + "\n").encode())
        m = sim.metrics
        share = m["sim_contact_time_share"]
        return (f"simulation ({m['sim_controller']}, {m['sim_duration_s']:.1f} s): tool error RMS "
                f"{m['sim_tool_position_error_rms_cm']:.2f} cm, face on the blade "
                f"{'–' if share is None else f'{100 * share:.1f} %'} of contact time, robot-scene contacts "
                f"{m['sim_robot_obstacle_contacts']}, swept area {100 * m['sim_area_coverage']:.1f} %")
