"""Plugin collision/sdf_grid: f_SDF (eq. 3) of obstacles ∪ no-go regions on a regular grid."""
from __future__ import annotations

from dataclasses import dataclass

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.plugins.collision.model import CollisionStage, MotionParams


@dataclass
class SdfGridParams(MotionParams):
    spacing_m: float = param(0.02, gt=0.0, help="grid spacing h [m]; trilinear error is below h")
    bounds_min: list[float] = param([], help="workspace box lower corner [m]; empty = meshes' bbox − padding_m")
    bounds_max: list[float] = param([], help="workspace box upper corner [m]; empty = meshes' bbox + padding_m")
    padding_m: float = param(1.0, ge=0.0, help="padding of the automatic workspace box around the meshes [m]")
    max_nodes: int = param(40_000_000, ge=8, help="refuse grids with more nodes than this (memory guard)")
    occupancy_rays: int = param(3, ge=1, help="rays per inside test (odd; majority vote against edge hits)")
    validation_points: int = param(4000, ge=1, help="random points on which the grid error is measured")
    seed: int = param(0, help="seed of the validation points")
    fine_spacing_m: float = param(0.004, ge=0.0, help="spacing of the finer grid over the surfaces [m]; 0 = none "
                                                     "(its error bound √3/2·h decides which tool spheres need an "
                                                     "exact mesh query in contact)")
    fine_padding_m: float = param(0.08, ge=0.0, help="the fine grid covers the surfaces' bounding box padded by this [m]")
    fine_max_nodes: int = param(16_000_000, ge=8, help="refuse fine grids with more nodes than this (memory guard)")
    storage: str = param("auto", choices=("auto", "dense", "blocks"),
                         help="grid storage: dense = every node; blocks = only blocks near the obstacles (a narrow band; "
                              "elsewhere a certified bound per block, for ship-size scenes); auto = blocks for a grid "
                              "above max_nodes / fine_max_nodes, dense otherwise (every scene that fits is unchanged)")
    block_cells: int = param(8, ge=1, help="blocks: cells per block edge")
    narrow_band_m: float = param(0.2, gt=0.0, help="blocks: the coarse grid stores every block that may be within "
                                                    "this of an obstacle surface [m] (above the largest robot sphere, "
                                                    "0.11 m for robot/uvms, plus the exact band: elsewhere the bounds decide alone)")
    fine_band_m: float = param(0.05, gt=0.0, help="blocks: the fine grid stores the blocks within this of a "
                                                   "surface [m]; elsewhere the coarse grid answers")

    def validate(self, where: str) -> None:
        super().validate(where)
        if self.occupancy_rays % 2 == 0:
            raise ConfigError(f"{where}.occupancy_rays = {self.occupancy_rays} must be odd")


@register
class SdfGridCollision(CollisionStage):
    name = "sdf_grid"
    version = "2"
    Params = SdfGridParams
    description = "precomputed signed distance field on a grid (Open3D), trilinear lookup"
