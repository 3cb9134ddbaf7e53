"""Plugin collision/fcl: exact distances to the obstacle meshes with python-fcl (no grid).

The checker then answers every f_SDF query exactly (fcl point-mesh distance, sign from
Open3D occupancy, no-go regions analytic): slower than the grid, for cross-checks and
final verification.
"""
from __future__ import annotations

from dataclasses import dataclass

from propcover.core.registry import register
from propcover.plugins.collision.model import CollisionStage, MotionParams


@dataclass
class FclParams(MotionParams):
    """Motion checking and the planning margin only: there is no grid to build."""


@register
class FclCollision(CollisionStage):
    name = "fcl"
    version = "2"
    Params = FclParams
    description = "exact mesh distances with python-fcl (verification, cross-checks)"
