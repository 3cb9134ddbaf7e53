"""Fixtures of the verify tests: the sweep scene (built once per session)."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import verify_scene  # noqa: E402


@pytest.fixture(scope="session")
def robot():
    return verify_scene.uvms()


@pytest.fixture(scope="session")
def collision(robot):
    return verify_scene.collision(robot)


@pytest.fixture(scope="session")
def surfaces(robot):
    return verify_scene.surfaces(robot)


@pytest.fixture(scope="session")
def path(robot):
    return verify_scene.sweep_path(robot)
