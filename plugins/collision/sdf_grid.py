"""Plugin collision/sdf_grid: f_SDF (eq. 3) of obstacles ∪ no-go regions on a regular grid."""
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
class SdfGridParams:
    spacing_m: float = param(0.02, gt=0.0, help="grid spacing h [m]; trilinear error is below h")
    bounds_min: list[float] = param([], help="workspace box lower corner [m]; empty = meshes' bbox − padding_m")
    bounds_max: list[float] = param([], help="workspace box upper corner [m]; empty = meshes' bbox + padding_m")
    padding_m: float = param(1.0, ge=0.0, help="padding of the automatic workspace box around the meshes [m]")
    max_nodes: int = param(40_000_000, ge=8, help="refuse grids with more nodes than this (memory guard)")
    motion_step_m: float = param(0.02, gt=0.0,
                                 help="Δ: max robot-sphere travel between checked states of a motion [m]")
    motion_min_step_m: float = param(0.0025, gt=0.0,
                                     help="finest Δ of the adaptive motion check [m] (discrete below)")
    planning_margin_m: float = param(0.002, ge=0.0, lt=0.01,
                                     help="planned states keep d_O > δ and clearance ≥ d_safe + δ [m] "
                                          "(absorbs the trajectory spline's deviation from the checked path)")
    occupancy_rays: int = param(3, ge=1, help="rays per inside test (odd; majority vote against edge hits)")
    validation_points: int = param(4000, ge=1, help="random points on which the grid error is measured")
    seed: int = param(0, help="seed of the validation points")

    def validate(self, where: str) -> None:
        if self.motion_min_step_m > self.motion_step_m:
            raise ConfigError(f"{where}: motion_min_step_m = {self.motion_min_step_m} must not exceed "
                              f"motion_step_m = {self.motion_step_m}")
        if self.occupancy_rays % 2 == 0:
            raise ConfigError(f"{where}.occupancy_rays = {self.occupancy_rays} must be odd")


@register
class SdfGridCollision(Stage):
    family = "collision"
    name = "sdf_grid"
    version = "1"
    Params = SdfGridParams
    inputs = {"obstacles": ObstacleSet, "robot": RobotSpec}
    outputs = {"collision": CollisionModel}
    code_deps = ("propcover.plugins.collision.geometry", "propcover.plugins.collision.model",
                 "propcover.plugins.collision.artifacts")
    description = "precomputed signed distance field on a grid (Open3D), trilinear lookup"

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        model = make_model(inputs["obstacles"], "sdf_grid", self.params, track=ctx.track)
        for msg in notes_for(model, inputs["robot"]):
            ctx.note(msg)
        return {"collision": model}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        log_model(outputs["collision"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        return []
