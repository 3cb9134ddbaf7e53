"""simulate/none: no physics simulation (the default; the plan stops at the verified trajectory)."""
from __future__ import annotations

from typing import Any

from propcover.core.registry import register
from propcover.core.stage import Stage, StageContext
from propcover.plugins.robot.artifacts import RobotSpec
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.simulate.artifacts import Simulation
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.verify.artifacts import VerifyReport


@register
class NoSimulate(Stage):
    """No simulation: an empty Simulation (``simulated = False``), so nothing is written for it."""

    family = "simulate"
    name = "none"
    version = "1"
    inputs = {"trajectory": Trajectory, "robot": RobotSpec, "surfaces": SurfaceSet, "obstacles": ObstacleSet,
              "report": VerifyReport}
    outputs = {"simulation": Simulation}
    description = "no physics simulation (set simulate=mujoco to execute the trajectory in MuJoCo)"

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        return {"simulation": Simulation.empty()}
