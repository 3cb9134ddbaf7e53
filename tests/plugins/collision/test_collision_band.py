"""Banded exact d_O: grid values only where they are certainly clear, exact (fcl-equal) elsewhere."""
from __future__ import annotations

import numpy as np
import pytest
from collision_scenes import ball_robot, dumbbell_robot

from propcover.core.errors import InputError
from propcover.core.registry import REGISTRY
from propcover.core.testing import run_stage
from propcover.plugins.collision.checker import CollisionChecker
from propcover.plugins.collision.model import make_model
from propcover.plugins.collision.sdf_grid import SdfGridParams

AGREE_M = 1e-4  # banded value vs python-fcl exact, in the band


@pytest.fixture(scope="module")
def default_scene():
    """The default scene's obstacles, with a 2 cm grid over a box around blade 0 and the rudder."""
    obstacles = run_stage(REGISTRY.get("scene", "bseries_rudder"), {}, {})["obstacles"]
    p = SdfGridParams(bounds_min=[-0.15, -0.2, -0.3], bounds_max=[0.75, 0.2, 0.5], validation_points=500)
    return obstacles, make_model(obstacles, "sdf_grid", p)


def test_banded_equals_fcl_in_band_and_bounds_it_outside(default_scene):
    obstacles, model = default_scene
    ck = CollisionChecker(model, ball_robot())
    rng = np.random.default_rng(3)
    names = list(obstacles.names)
    V = np.concatenate([obstacles.vertices[names.index("prop_blade_0")], obstacles.vertices[names.index("rudder")]])
    lo = model.grid_origin + 0.03
    hi = model.grid_origin + model.spacing_m * (np.array(model.grid.shape) - 1) - 0.03
    V = V[np.all((V > lo) & (V < hi), axis=1)]
    K = 10_000
    c = V[rng.integers(0, len(V), K)] + rng.uniform(-0.04, 0.04, size=(K, 3))
    r = rng.uniform(0.0, 0.03, size=K)
    banded = ck.sphere_clearance(c, r)
    exact = ck.sphere_clearance(c, r, exact=True)  # python-fcl, the verifier's reference
    grid = ck.sphere_clearance(c, r, grid_only=True).astype(float)
    band = grid <= ck.exact_band_m
    deep = grid < -ck.exact_band_m  # certainly inside: the grid value is kept
    answered = band & ~deep
    assert answered.sum() > 2000 and (~band).sum() > 1000
    assert np.max(np.abs(banded[answered] - exact[answered])) <= AGREE_M
    assert np.allclose(banded[~answered], grid[~answered], atol=1e-6)  # (float32 radii in grid_only)
    assert np.all(banded <= exact + ck.grid_error_bound_m)
    assert np.all(exact[~band] > 0) and np.all(exact[deep] < 0)
    # the grid alone is off by millimetres here (why the band is needed at all)
    assert np.max(np.abs(grid - exact)) > 10 * AGREE_M


def _grid_overestimates(ck: CollisionChecker, rng: np.random.Generator) -> np.ndarray:
    """A point where the grid's f_SDF exceeds the exact one by > 3 mm (near the rudder's edges)."""
    edges = np.array([[0.525, 0.4, 0.0], [0.525, 0.0, 0.5], [0.525, -0.4, 0.0], [0.675, 0.4, 0.0]])
    pts = edges[rng.integers(0, len(edges), 4000)] + rng.uniform(-0.06, 0.06, size=(4000, 3))
    pts[:, 1] = np.clip(pts[:, 1], -0.45, 0.45)
    excess = ck.sdf(pts).astype(float) - ck.exact_sdf(pts)
    k = int(np.argmax(np.where(ck.exact_sdf(pts) > 0.01, excess, -np.inf)))
    assert excess[k] > 0.003
    return pts[k]


def test_grid_positive_exact_negative_is_invalid(grid_model):
    probe = CollisionChecker(grid_model, ball_robot())
    p = _grid_overestimates(probe, np.random.default_rng(1))
    g, ex = float(probe.sdf(p[None])[0]), float(probe.exact_sdf(p[None])[0])
    ck = CollisionChecker(grid_model, ball_robot(radius=0.5 * (g + ex)))  # grid says clear, exact says hit
    xi = np.r_[p, 0.0, 0.0, 0.0]
    assert float(ck.sphere_clearance(ck.kin.sphere_centers(xi[None]), grid_only=True).min()) > 0
    assert ck.min_distance(xi) < 0
    assert not ck.valid(xi)
    assert abs(ck.d_O(xi) - ck.min_distance(xi)) <= AGREE_M
    # a motion through it is refused too, and one starting there
    a, b = xi - np.r_[0.0, 0.0, 0.05, 0, 0, 0], xi + np.r_[0.0, 0.0, 0.05, 0, 0, 0]
    if ck.valid(a) and ck.valid(b):
        assert not ck.motion_valid(a, b)
    assert not ck.motion_valid(xi, a)


def test_d_O_is_min_of_banded_spheres(grid_model):
    ck = CollisionChecker(grid_model, dumbbell_robot())
    rng = np.random.default_rng(2)
    X = rng.uniform(ck.robot.pos_lower, ck.robot.pos_upper, size=(3000, 6))
    per_sphere = ck.sphere_clearance(ck.kin.sphere_centers(X))
    d = ck.d_O(X)
    ok, d2, lower = ck.evaluate_bounds(X)
    assert np.array_equal(d, d2) and np.all(lower <= d)
    clear = d > -ck.exact_band_m  # certainly-colliding configurations skip the exact query
    assert clear.sum() > 1000
    assert np.allclose(d[clear], per_sphere[clear].min(axis=1), atol=1e-7)
    assert np.all(d[~clear] < 0) and not ok[~clear].any()
    exact = ck.min_distance(X[:400])
    assert np.all(lower[:400] <= exact + 1e-6)


def test_band_may_not_be_narrower_than_the_grid_error(grid_model):
    ck = CollisionChecker(grid_model, ball_robot())
    assert ck.exact_band_m >= 0.5 * np.sqrt(3) * grid_model.spacing_m
    with pytest.raises(InputError, match="exact_band_m"):
        CollisionChecker(grid_model, ball_robot(), exact_band_m=0.005)
    wide = CollisionChecker(grid_model, ball_robot(), exact_band_m=0.05)
    assert wide.exact_band_m == 0.05
