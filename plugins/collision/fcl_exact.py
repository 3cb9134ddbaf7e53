"""Plugin collision/fcl: exact distances to the obstacle meshes with python-fcl (no grid).

The checker then answers every f_SDF query exactly (fcl point-mesh distance, sign from
Open3D occupancy, no-go regions analytic): slower than the grid, for cross-checks and
final verification.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.collision.model import log_model, make_model, notes_for
from propcover.plugins.scene.artifacts import ObstacleSet, RobotSpec


@dataclass
class FclParams:
    motion_step_m: float = param(0.02, gt=0.0,
                                 help="Δ: max robot-sphere travel between checked states of a motion [m]")
    motion_min_step_m: float = param(0.0025, gt=0.0,
                                     help="finest Δ of the adaptive motion check [m] (discrete below)")
    planning_margin_m: float = param(0.002, ge=0.0, lt=0.01,
                                     help="planned states keep d_O > δ and clearance ≥ d_safe + δ [m] "
                                          "(absorbs the trajectory spline's deviation from the checked path)")

    def validate(self, where: str) -> None:
        if self.motion_min_step_m > self.motion_step_m:
            raise ConfigError(f"{where}: motion_min_step_m = {self.motion_min_step_m} must not exceed "
                              f"motion_step_m = {self.motion_step_m}")


@register
class FclCollision(Stage):
    family = "collision"
    name = "fcl"
    version = "1"
    Params = FclParams
    inputs = {"obstacles": ObstacleSet, "robot": RobotSpec}
    outputs = {"collision": CollisionModel}
    code_deps = ("propcover.plugins.collision.geometry", "propcover.plugins.collision.model",
                 "propcover.plugins.collision.artifacts")
    description = "exact mesh distances with python-fcl (verification, cross-checks)"

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        model = make_model(inputs["obstacles"], "fcl", self.params)
        for msg in notes_for(model, inputs["robot"]):
            ctx.note(msg)
        return {"collision": model}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        log_model(outputs["collision"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        return []
