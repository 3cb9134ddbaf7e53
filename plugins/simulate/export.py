"""Files of a simulation: ``simulation.json``, ``simulation/model.xml``, ``plots/simulate_tracking.png``."""
from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from propcover.plugins.simulate.artifacts import Simulation


def simulation_document(sim: Simulation) -> dict:
    """``simulation.json``: the metrics, the gains, every robot-scene contact and the time series
    (one list per quantity, sampled at ``rate_hz``; docs/outputs.md)."""
    def col(a: np.ndarray, digits: int) -> list:
        return np.round(np.asarray(a, float), digits).tolist()

    return {
        "method": sim.method, "controller": sim.controller, "rate_hz": sim.rate_hz,
        "metrics": {k: v for k, v in sim.metrics.items() if k != "sim_gains"},
        "gains": sim.metrics.get("sim_gains", {}),
        "obstacle_contacts": sim.obstacle_contacts,
        "dof_names": sim.dof_names,
        "series": {
            "t_s": col(sim.t, 4),
            "xi": col(sim.xi, 7), "xi_ref": col(sim.xi_ref, 7),
            "tool_position_error_m": col(sim.tool_pos_err_m, 6),
            "tool_orientation_error_rad": col(sim.tool_ang_err_rad, 6),
            "planned_contact": sim.planned_contact.astype(int).tolist(),
            "in_contact": sim.in_contact.astype(int).tolist(),
            "normal_force_n": col(sim.normal_force_n, 4),
            "thruster_wrench": col(sim.wrench, 4),
            "joint_effort_nm": col(sim.joint_effort, 5),
        },
    }


def plot_tracking(sim: Simulation, path: Path) -> Path:
    """Tool position and orientation error, and the normal force with the contact segments shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    t = sim.t
    planned = sim.planned_contact.astype(bool)
    for a in ax:
        a.fill_between(t, 0, 1, where=planned, transform=a.get_xaxis_transform(), color="tab:green", alpha=0.08,
                       step="post", label="planned contact")
    m = sim.metrics
    ax[0].plot(t, sim.tool_pos_err_m * 100, lw=0.8, color="tab:blue")
    ax[0].set_ylabel("tool position\nerror [cm]")
    ax[0].set_title(f"MuJoCo execution ({sim.controller}): tool error RMS {m['sim_tool_position_error_rms_cm']:.2f} cm, "
                    f"current {m['sim_current_m_s']} m/s")
    ax[1].plot(t, np.degrees(sim.tool_ang_err_rad), lw=0.8, color="tab:purple")
    ax[1].set_ylabel("tool axis\nerror [deg]")
    ax[2].plot(t, sim.normal_force_n, lw=0.8, color="tab:red", label="normal force")
    lost = planned & ~sim.in_contact.astype(bool)
    if lost.any():
        ax[2].plot(t[lost], np.zeros(lost.sum()), "|", color="black", ms=6, label="face off the blade (planned contact)")
    ax[2].set_ylabel("normal force [N]")
    ax[2].set_xlabel("t [s]")
    ax[2].legend(loc="upper right", fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


SIM_LINK_PREFIX = "sim_"


def sim_urdf(urdf: str) -> str:
    """The URDF with every link named ``sim_<link>`` (joints keep their names), so the simulated
    robot's frames do not collide with the planned robot's in one recording."""
    import re

    return re.sub(r'(<link\s+name="|<(?:parent|child)\s+link=")([^"]+")', lambda m: m.group(1) + SIM_LINK_PREFIX + m.group(2),
                  urdf)


def log_simulation(rec: Any, entity: str, sim: Simulation) -> None:
    """run.rrd: the simulated robot under ``/<entity>`` and its time series under
    ``/<entity>/series/*`` on ``sim_time`` (nothing for ``simulate/none``)."""
    import rerun as rr

    from propcover.export.rerun_playback import log_robot_motion
    from propcover.export.urdf_frames import UrdfFrames

    if not sim.simulated:
        return
    if sim.urdf and UrdfFrames.parse(sim.urdf).links:
        moving = SimpleNamespace(urdf=sim_urdf(sim.urdf), t_u=sim.t, xi_u=sim.xi, dof_names=sim.dof_names,
                                 floating_base=sim.floating_base)
        log_robot_motion(rec, entity, moving, moving)
    times = [rr.TimeColumn("sim_time", duration=sim.t)]
    for name, values in (("tool_position_error_cm", sim.tool_pos_err_m * 100),
                         ("tool_axis_error_deg", np.degrees(sim.tool_ang_err_rad)),
                         ("normal_force_n", sim.normal_force_n),
                         ("face_on_blade", sim.in_contact.astype(float)),
                         ("planned_contact", sim.planned_contact.astype(float))):
        rec.send_columns(f"/{entity}/series/{name}", indexes=times,
                         columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def write_simulation(sim: Simulation, folder: Path) -> list[Path]:
    """The simulation's files in the run folder (none for ``simulate/none``)."""
    if not sim.simulated:
        return []
    folder.mkdir(parents=True, exist_ok=True)
    doc = folder / "simulation.json"
    doc.write_text(json.dumps(simulation_document(sim)) + "\n")
    xml = folder / "simulation" / "model.xml"
    xml.parent.mkdir(parents=True, exist_ok=True)
    xml.write_text(sim.model_xml)
    return [doc, xml, plot_tracking(sim, folder / "plots" / "simulate_tracking.png")]
