"""Fixtures of the lift-off tests: the collision tests' box scene and a checker on it."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "collision"))

from collision_scenes import box_scene, dumbbell_robot  # noqa: E402

from propcover.plugins.scene.artifacts import SurfaceSet  # noqa: E402
from propcover.core.testing import run_stage  # noqa: E402
from propcover.plugins.collision.checker import CollisionChecker  # noqa: E402
from propcover.plugins.collision.sdf_grid import SdfGridCollision  # noqa: E402


@pytest.fixture(scope="session")
def checker():
    robot = dumbbell_robot(radius=0.04, arm_m=0.2, lim=1.0)
    model = run_stage(SdfGridCollision, {"spacing_m": 0.02, "padding_m": 0.5, "validation_points": 200},
                      {"obstacles": box_scene(), "surfaces": SurfaceSet.empty(), "robot": robot})["collision"]
    return CollisionChecker(model, robot)
