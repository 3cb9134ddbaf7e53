"""Lift-off planners: valid paths (independent dense check), exact endpoints, failures, seeds."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from propcover.plugins.scene.artifacts import SurfaceSet  # noqa: E402
from propcover.core.errors import ConfigError, RegistryError
from propcover.plugins.liftoff import (
    LiftoffResult,
    make_planner,
    path_length,
    planner_from_config,
    planner_names,
    register_planner,
)
from propcover.plugins.liftoff.ompl_rrt_connect import RRTConnectParams

CONFIGS = Path(__file__).parents[3] / "configs" / "liftoff"
# in front of the rudder (x < 0.525), and behind it (x > 0.675): the rudder is in between
A = np.array([0.35, 0.0, 0.0, 0.0, 0.0, 0.0])
B = np.array([0.85, 0.0, 0.0, 0.0, 0.0, 0.0])


def independent_check(checker, path: np.ndarray, step_m: float = 0.002) -> float:
    """Exact (fcl) min clearance over every segment sampled at ≤ step_m sphere travel."""
    dense = np.concatenate([checker.motion_samples(path[k], path[k + 1], step_m=step_m)
                            for k in range(len(path) - 1)])
    assert np.all(checker.kin.within_limits(dense))
    assert np.all(checker.kin.clearance(dense) >= checker.d_safe)
    return float(checker.min_distance(dense).min())


@pytest.mark.parametrize("name", ["ompl_rrt_connect", "straight_shortcut"])
def test_path_around_the_rudder_is_valid(checker, name):
    assert checker.valid(A) and checker.valid(B) and not checker.motion_valid(A, B)
    res = make_planner(name, {"time_limit_s": 10.0}, checker).plan(A, B, seed=1)
    assert isinstance(res, LiftoffResult)
    assert res.ok, res.reason
    assert np.array_equal(res.path[0], A) and np.array_equal(res.path[-1], B)
    assert len(res.path) >= 3  # it has to go around
    assert res.length == pytest.approx(path_length(res.path))
    assert res.length >= np.linalg.norm(B - A)
    assert checker.path_valid(res.path)
    # the grid is 2 cm; the exact clearance may dip below 0 by at most the grid error
    assert independent_check(checker, res.path) > -checker.model.grid_error_m
    assert res.states_checked > 0 and res.stats["checks_per_s"] > 0


def test_straight_line_is_taken_when_free(checker):
    # a clears the box by 1 cm (it used to touch it: d_O = 4e-9 m, inside the planning margin)
    a, b = np.array([-0.2, 0.31, 0.0, 0, 0, 0]), np.array([0.2, 0.35, 0.1, 0, 0, 0.3])
    res = make_planner("straight_shortcut", {}, checker).plan(a, b, seed=0)
    assert res.ok and len(res.path) == 2 and res.stats["straight"]
    res = make_planner("ompl_rrt_connect", {}, checker).plan(a, b, seed=0)
    assert res.ok and len(res.path) == 2  # simplified to the straight segment


@pytest.mark.parametrize("name", ["ompl_rrt_connect", "straight_shortcut"])
def test_goal_inside_an_obstacle_is_a_recorded_failure(checker, name):
    inside = np.array([0.6, 0.0, 0.0, 0, 0, 0])  # rudder centre
    res = make_planner(name, {"time_limit_s": 0.5}, checker).plan(A, inside, seed=0)
    assert not res.ok and "goal" in res.reason and "collision" in res.reason
    assert res.path.shape == (0, 6) and res.length == float("inf")
    res = make_planner(name, {"time_limit_s": 0.5}, checker).plan(np.full(6, 5.0), A, seed=0)
    assert not res.ok and "start" in res.reason and "limits" in res.reason


def test_unreachable_goal_is_a_recorded_failure(checker):
    """A valid goal inside a closed cage of obstacles: no path, reported after the time limit."""
    from collision_scenes import box_scene

    from propcover.core.testing import run_stage
    from propcover.plugins.collision.checker import CollisionChecker
    from propcover.plugins.collision.sdf_grid import SdfGridCollision
    from propcover.plugins.scene.artifacts import ObstacleSet

    scene = box_scene()
    # a closed hollow cube around (−0.2, −0.5, 0): outer 0.66 m, wall 0.04 m (two nested boxes
    # as no-go regions cannot be hollow, so use six wall boxes)
    c, o, w = np.array([-0.2, -0.5, 0.0]), 0.33, 0.04
    walls = []
    for ax in range(3):
        for sgn in (-1, 1):
            lo, hi = c - o, c + o
            lo[ax], hi[ax] = (c[ax] + sgn * (o - w), c[ax] + sgn * o) if sgn > 0 else (c[ax] - o, c[ax] - o + w)
            walls.append({"name": f"wall{ax}{sgn}", "type": "box", "min": lo.tolist(), "max": hi.tolist()})
    caged = ObstacleSet(scene.names, scene.vertices, scene.faces, scene.no_go + walls)
    model = run_stage(SdfGridCollision, {"spacing_m": 0.02, "padding_m": 0.5, "validation_points": 100},
                      {"obstacles": caged, "surfaces": SurfaceSet.empty(), "robot": checker.robot})["collision"]
    ck = CollisionChecker(model, checker.robot)
    goal = np.array([*c, 0, 0, 0.0])
    assert ck.valid(goal)
    res = make_planner("ompl_rrt_connect", {"time_limit_s": 0.5}, ck).plan(A, goal, seed=0)
    assert not res.ok and "no path" in res.reason and res.seconds >= 0.5


def test_fixed_seed_is_deterministic(checker):
    p = make_planner("ompl_rrt_connect", {"time_limit_s": 10.0, "seed": 4}, checker)
    r1, r2, r3 = p.plan(A, B, seed=2), p.plan(A, B, seed=2), p.plan(A, B, seed=3)
    assert r1.ok and r2.ok and r3.ok
    assert np.array_equal(r1.path, r2.path)
    assert not (r1.path.shape == r3.path.shape and np.array_equal(r1.path, r3.path))
    q = make_planner("straight_shortcut", {"time_limit_s": 10.0}, checker)
    assert np.array_equal(q.plan(A, B, seed=5).path, q.plan(A, B, seed=5).path)


def test_registry_and_configs(checker):
    assert {"ompl_rrt_connect", "straight_shortcut"} <= set(planner_names())
    with pytest.raises(RegistryError, match="unknown lift-off planner 'bitstar'"):
        make_planner("bitstar", {}, checker)
    with pytest.raises(RegistryError, match="duplicate"):
        register_planner("ompl_rrt_connect", RRTConnectParams, lambda p, c: None)
    with pytest.raises(ConfigError, match="unknown param"):
        make_planner("ompl_rrt_connect", {"time_limit": 1.0}, checker)
    with pytest.raises(ConfigError, match="time_limit_s"):
        make_planner("ompl_rrt_connect", {"time_limit_s": -1.0}, checker)
    for f in sorted(CONFIGS.glob("*.yaml")):
        cfg = yaml.safe_load(f.read_text())
        planner = planner_from_config(cfg, checker)
        assert planner.name == cfg["plugin"] == f.stem
    with pytest.raises(ConfigError, match="plugin"):
        planner_from_config({"seed": 1}, checker)
