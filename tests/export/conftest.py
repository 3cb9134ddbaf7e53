"""A small synthetic run for the export tests: the UVMS robot and a TOPP-RA trajectory of its DOFs."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.core.registry import REGISTRY
from propcover.core.testing import run_stage
from propcover.plugins.timeparam.synthetic import synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam


@pytest.fixture(scope="session")
def uvms():
    """The default robot (robot/uvms): its URDF has the DOF names of the synthetic path."""
    return run_stage(REGISTRY.get("robot", "uvms"), {}, {"surfaces": SurfaceSet.empty()})["robot"]


@pytest.fixture(scope="session")
def small_traj():
    """About 80 knots with contact sweeps and lift-offs, resampled at 5 Hz, some roll."""
    path = synthetic_path(80, n_sweeps=2)
    path.xi[:, 3] += 0.1 * np.sin(np.arange(len(path.xi)) * 0.05)
    return run_stage(ToppraTimeParam, {"rate_hz": 5.0}, {"path": path, "robot": synthetic_robot()})["trajectory"]
