"""Shared fixtures of the collision tests: a small box scene and its models (built once)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from collision_scenes import GRID_PARAMS, box_scene  # noqa: E402

from propcover.plugins.scene.artifacts import SurfaceSet  # noqa: E402
from propcover.plugins.collision.fcl_exact import FclCollision  # noqa: E402
from propcover.plugins.collision.sdf_grid import SdfGridCollision  # noqa: E402
from propcover.core.testing import run_stage  # noqa: E402



@pytest.fixture(scope="session")
def scene():
    return box_scene(with_open_mesh=True)


@pytest.fixture(scope="session")
def grid_model(scene):
    from collision_scenes import ball_robot

    return run_stage(SdfGridCollision, GRID_PARAMS,
                     {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})["collision"]


@pytest.fixture(scope="session")
def fcl_model(scene):
    from collision_scenes import ball_robot

    return run_stage(FclCollision, {}, {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})["collision"]
