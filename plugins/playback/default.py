"""playback/default: the verified trajectory with the robot that moves, for the people who use it.

It is the one node that sees the trajectory, the robot and the verification together, so it
writes what needs them:
``trajectory.mcap`` (ROS 2: ``/robot_description``, ``/tf_static``, ``/tf`` of every moving
link, ``/joint_states``, ``/clock``, the contact markers; ``propcover.export.ros2_bag``) and,
in run.rrd, the URDF as the robot with its joints animated on ``sim_time``
(``propcover.export.rerun_playback.log_robot_motion``) and the run's blueprint
(``propcover.export.rerun_blueprint``); the MCAP's metadata record ``propcover.verification``
holds the verdict and the metrics. With a simulation (``simulate=mujoco``) the bag also holds
the simulated states (``/sim/*``) and run.rrd the simulated robot beside the planned one. Its
outputs are its inputs, unchanged: nothing is computed, only checked (every arm DOF is a joint
of the URDF). It comes last, after verify and simulate.

Log times of the MCAP start at ``start_time``; by default the run's wall-clock start, i.e.
when Hydra wrote the run folder's ``.hydra/config.yaml`` (the job's first step; without it,
as from a Runner used in Python, the time of the export).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage, StageContext
from propcover.plugins.robot.artifacts import RobotSpec
from propcover.plugins.simulate.artifacts import Simulation
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.verify.artifacts import VerifyReport


def parse_start_time(text: str | float, where: str = "playback.start_time") -> int | None:
    """``start_time`` → ns since the Unix epoch: ISO 8601 (a time without a zone is UTC) or
    seconds since the epoch; empty → None (the run's start)."""
    text = str(text).strip()
    if not text:
        return None
    try:
        return int(round(float(text) * 1e9))
    except ValueError:
        pass
    try:
        dt = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise ConfigError(f"{where} = {text!r} is neither ISO 8601 (2025-06-01T12:00:00Z) nor seconds "
                          "since the Unix epoch") from None
    if dt.tzinfo is None:
        dt = dt.replace(tzinfo=timezone.utc)
    return int(round(dt.timestamp() * 1e9))


def run_start_ns(folder: Path) -> int:
    """The run's wall-clock start [ns]: the modification time of ``.hydra/config.yaml``, which Hydra
    writes as the job starts; the time now when the folder has none."""
    marker = Path(folder) / ".hydra" / "config.yaml"
    return marker.stat().st_mtime_ns if marker.is_file() else time.time_ns()


@dataclass
class PlaybackParams:
    """playback/default: how the trajectory is shown; nothing here changes the plan (no cache key)."""

    start_time: str | float = param("", semantic=False,
                                    help="log time of t = 0 in trajectory.mcap: ISO 8601 (2025-06-01T12:00:00Z) or "
                                         "seconds since the Unix epoch; empty = the run's start")

    def validate(self, where: str) -> None:
        parse_start_time(self.start_time, f"{where}.start_time")


def verification_metadata(report: VerifyReport) -> dict[str, str]:
    """The MCAP metadata record of the verification: ``passed``, ``failed`` (comma-separated) and
    every metric of metrics.json, as strings."""
    doc = {"passed": "true" if report.passed else "false", "failed": ",".join(report.failed)}
    doc.update({str(k): str(v) for k, v in report.metrics.items()})
    return doc


def check_robot_frames(traj: Trajectory, robot: RobotSpec) -> None:
    """Every arm DOF of ``traj`` must be a joint of the robot's URDF (when the URDF has links)."""
    from propcover.export.urdf_frames import UrdfFrames

    try:
        tree = UrdfFrames.parse(robot.urdf)
        if tree.links:
            tree.split(list(traj.dof_names[6 if traj.floating_base else 0:]))
    except (KeyError, ValueError) as exc:
        raise InputError(f"playback: the trajectory cannot be shown with this robot: {exc.args[0]}") from None


@register
class DefaultPlayback(Stage):
    """The verified trajectory with its robot: trajectory.mcap (ROS 2), the URDF robot and the blueprint in run.rrd."""

    family = "playback"
    name = "default"
    version = "2"
    Params = PlaybackParams
    inputs = {"trajectory": Trajectory, "robot": RobotSpec, "report": VerifyReport, "simulation": Simulation}
    outputs = {"trajectory": Trajectory, "robot": RobotSpec, "report": VerifyReport, "simulation": Simulation}
    description = "the trajectory with its robot: ROS 2 MCAP, the URDF robot in rerun, the run's blueprint"

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        check_robot_frames(inputs["trajectory"], inputs["robot"])
        return {port: inputs[port] for port in self.outputs}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        """The URDF robot moving on sim_time under ``/<path>``, the world's z-up convention and
        the run's blueprint."""
        import rerun as rr

        from propcover.export.rerun_blueprint import run_blueprint
        from propcover.export.rerun_playback import log_robot_motion
        from propcover.export.urdf_frames import UrdfFrames

        if UrdfFrames.parse(outputs["robot"].urdf).links:
            log_robot_motion(rec, path, outputs["trajectory"], outputs["robot"])
        rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # the world frame: z up (docs/outputs.md)
        rec.send_blueprint(run_blueprint({"playback": path}))

    def start_ns(self, folder: Path) -> int:
        """The MCAP's log time of t = 0 [ns]: ``start_time``, else the run's start."""
        start = parse_start_time(self.params.start_time)
        return run_start_ns(Path(folder)) if start is None else start

    def export_inputs(self, folder: Path) -> dict[str, Any] | None:
        """With a fixed ``start_time`` the bag is a function of the outputs (cached); by default
        its log times start at the run's start, so every run writes its own (None: not cached)."""
        start = parse_start_time(self.params.start_time)
        return None if start is None else {"start_time_ns": start}

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        """``trajectory.mcap`` (docs/outputs.md), its log times from ``start_time`` or the run's start."""
        from propcover.export.ros2_bag import write_mcap

        folder = Path(folder)
        start = self.start_ns(folder)
        return [write_mcap(outputs["trajectory"], outputs["robot"], folder / "trajectory.mcap", start_time_ns=start,
                           metadata={"propcover.verification": verification_metadata(outputs["report"])},
                           simulation=outputs["simulation"])]
