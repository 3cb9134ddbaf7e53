"""CollisionChecker: d_O, validity, motion checks and exact min_distance, on small robots."""
from __future__ import annotations

import numpy as np
import pytest
from collision_scenes import RUDDER_CENTER, RUDDER_EXTENTS, ball_robot, dumbbell_robot

from propcover.plugins.collision.checker import CollisionChecker

FACE_X = RUDDER_CENTER[0] - RUDDER_EXTENTS[0] / 2  # rudder face toward −x: x = 0.525


def xi(x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0) -> np.ndarray:
    return np.array([x, y, z, roll, pitch, yaw], float)


@pytest.fixture(scope="module")
def ball(grid_model):
    return CollisionChecker(grid_model, ball_robot(radius=0.05))


def test_d_O_is_sdf_minus_radius(ball):
    # ball centre 0.2 m in front of the rudder face: d_O = 0.2 − 0.05
    X = np.stack([xi(FACE_X - 0.2, y, z) for y, z in [(0, 0), (0.2, 0.1), (-0.3, -0.2)]])
    assert np.allclose(ball.d_O(X), 0.15, atol=0.003)
    assert isinstance(ball.d_O(X[0]), float)
    assert np.allclose(ball.min_distance(X), 0.15, atol=1e-6)


def test_d_O_matches_exact_min_distance(grid_model):
    ck = CollisionChecker(grid_model, dumbbell_robot())
    rng = np.random.default_rng(0)
    X = rng.uniform(ck.robot.pos_lower, ck.robot.pos_upper, size=(600, 6))
    lo = grid_model.grid_origin
    hi = lo + grid_model.spacing_m * (np.array(grid_model.grid.shape) - 1)
    c = ck.kin.sphere_centers(X)
    inside = np.all((c > lo) & (c < hi), axis=(1, 2))  # outside the grid d_O is a lower bound only
    X = X[inside]
    assert len(X) > 100
    assert np.max(np.abs(ck.d_O(X) - ck.min_distance(X))) <= grid_model.spacing_m
    assert np.all(ck.d_O(X) <= ck.min_distance(X) + grid_model.spacing_m)


def test_valid_combines_limits_clearance_and_collision(ball):
    free = xi(0.0, 0.3, 0.0)
    assert ball.valid(free)
    assert not ball.valid(xi(FACE_X + 0.02, 0.0, 0.0))  # inside the rudder
    assert not ball.valid(xi(FACE_X - 0.04, 0.0, 0.0))  # ball overlaps the face (radius 0.05)
    assert not ball.valid(xi(-0.85, 0.0, 0.0))  # inside the no-go box
    assert not ball.valid(xi(0.0, 0.3, 0.69))  # sphere pokes over the no-go halfspace z > 0.7
    assert not ball.valid(xi(0.0, 0.3, 0.0, roll=0.6))  # roll beyond its limit
    assert not ball.valid(np.full(6, np.nan))
    ok = ball.valid(np.stack([free, xi(FACE_X + 0.02)]))
    assert ok.tolist() == [True, False]


def test_clearance_constraint(grid_model):
    spec = ball_robot()
    spec.d_safe_m = 0.7  # the tool frame is only 0.6 m ahead of the vehicle
    assert not CollisionChecker(grid_model, spec).valid(xi(0.0, 0.3, 0.0))


def test_motion_through_the_rudder_is_invalid(ball):
    a, b = xi(FACE_X - 0.2, 0.0, 0.0), xi(FACE_X + 0.35, 0.0, 0.0)  # b is behind the rudder (x = 0.875)
    assert ball.valid(a) and ball.valid(b)
    assert not ball.motion_valid(a, b)
    assert ball.motion_valid(a, xi(FACE_X - 0.2, 0.3, 0.1))


def test_rotating_dumbbell_hits_the_rudder(grid_model):
    ck = CollisionChecker(grid_model, dumbbell_robot(radius=0.04, arm_m=0.25))
    # balls along ±y at x = face − 0.1; rotating by yaw swings one ball into the rudder
    a, b = xi(FACE_X - 0.1, 0.0, 0.0, yaw=0.0), xi(FACE_X - 0.1, 0.0, 0.0, yaw=np.pi)
    assert ck.valid(a) and ck.valid(b)
    assert not ck.motion_valid(a, b)
    L = ck.lipschitz()
    assert np.allclose(L[:3], 1.25, rtol=1e-3)  # translations: exactly 1, times the safety factor
    # roll and yaw swing the balls at 0.25 m; pitch only by 0.25·sin(roll), |roll| ≤ 0.5
    assert L[3] >= 0.25 and L[5] >= 0.25 and L[4] >= 0.25 * np.sin(0.5)


def test_valid_motions_are_valid_densely(grid_model):
    """Independent check: accepted motions have exact clearance ≥ −tol at 1 mm sphere travel."""
    ck = CollisionChecker(grid_model, dumbbell_robot())
    rng = np.random.default_rng(5)
    lo, hi = ck.robot.pos_lower * 0.8, ck.robot.pos_upper * 0.8
    accepted = 0
    for _ in range(60):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        b = a + 0.3 * (b - a) / np.linalg.norm(b - a)
        if not (ck.valid(a) and ck.valid(b)) or not ck.motion_valid(a, b):
            continue
        accepted += 1
        dense = ck.motion_samples(a, b, step_m=0.001)
        assert ck.min_distance(dense).min() > -grid_model.spacing_m / 2
        assert np.all(ck.d_O(dense) > -grid_model.motion_min_step_m)
    assert accepted >= 10


def test_fcl_model_answers_the_same(fcl_model, grid_model):
    exact, grid = CollisionChecker(fcl_model, ball_robot()), CollisionChecker(grid_model, ball_robot())
    X = np.stack([xi(FACE_X - 0.2), xi(FACE_X + 0.02), xi(0.0, 0.3, 0.0), xi(-0.85)])
    assert exact.valid(X).tolist() == grid.valid(X).tolist() == [True, False, True, False]
    assert np.allclose(exact.d_O(X), exact.min_distance(X))


def test_coarse_first_motion_samples_change_no_answer_and_no_count(grid_model, monkeypatch):
    """Motions evaluated coarse first (a failing one decided from every 8th sample) give the
    answers and the states_checked of evaluating every sample in one batch, the planners'
    budget unit: random long segments through the rudder, many of them failing."""
    from propcover.plugins.collision import checker as checker_module

    rng = np.random.default_rng(11)
    robot = dumbbell_robot()
    lo, hi = robot.pos_lower * 0.8, robot.pos_upper * 0.8
    A, B = rng.uniform(lo, hi, size=(80, 6)), rng.uniform(lo, hi, size=(80, 6))

    def answers(stride: int) -> tuple[np.ndarray, list[bool], int, int]:
        monkeypatch.setattr(checker_module, "MOTION_COARSE_STRIDE", stride)
        ck = CollisionChecker(grid_model, robot)
        batched = ck.motions_valid(A, B)
        one = [ck.motion_valid(a, b) for a, b in zip(A, B)]
        return batched, one, ck.states_checked, ck.exact_queries

    all_at_once = answers(1)  # stride 1: every sample is a coarse one, one batch
    coarse = answers(8)
    assert 10 <= int(all_at_once[0].sum()) <= 70  # both kinds of segment are tested
    assert np.array_equal(coarse[0], all_at_once[0]) and coarse[1] == all_at_once[1]
    assert coarse[2] == all_at_once[2]  # the same budget spent
    assert coarse[3] < all_at_once[3]  # ... for less work: the spared samples are not evaluated
