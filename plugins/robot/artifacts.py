"""Port types of the robot family.

``RobotSpec`` is defined in ``propcover.plugins.scene.artifacts`` (where the scene family
first declared it) and re-exported here, so robot code imports it from its own family.
"""
from __future__ import annotations

from propcover.plugins.scene.artifacts import RobotSpec

__all__ = ["RobotSpec"]
