"""Time parameterisation: the arclength spline, eq. (8) NLP vs TOPP-RA, limits at fine resampling."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.core.errors import InputError
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.assembly.artifacts import CSpacePath
from propcover.plugins.timeparam.casadi_nlp import CasadiNlpTimeParam
from propcover.plugins.timeparam.spline import build_arclength_path
from propcover.plugins.timeparam.synthetic import synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam
from propcover.plugins.verify.checks import consistency_check, hermite_extrema


@pytest.fixture(scope="module")
def path300() -> CSpacePath:
    return synthetic_path(300, n_sweeps=3)


@pytest.fixture(scope="module")
def trajs(path300):
    robot = synthetic_robot()
    out = {}
    for cls in (ToppraTimeParam, CasadiNlpTimeParam):
        out[cls.name] = run_stage(cls, {"rate_hz": 200.0}, {"path": path300, "robot": robot})["trajectory"]
    return out


def test_spline_drops_repeats_and_breaks_at_segment_joints(path300):
    ap = build_arclength_path(path300, stop_angle_deg=180.0)
    steps = np.linalg.norm(np.diff(ap.xi, axis=0), axis=1)
    assert steps.min() > 1e-9  # no zero-length step survives
    assert len(ap.xi) < len(path300.xi)  # the synthetic path has repeated rows
    joints = {p.k1 for p in ap.pieces[:-1]}
    seg_changes = set(np.flatnonzero(np.diff(ap.segment) != 0).tolist())
    assert joints == seg_changes  # with stop_angle 180 pieces end exactly at segment joints
    for p in ap.pieces:  # the spline interpolates the knots
        lk = ap.l[p.k0:p.k1 + 1]
        assert np.allclose(p.eval(lk), ap.xi[p.k0:p.k1 + 1], atol=1e-12)


def test_corner_stops_keep_the_spline_an_arclength_parameterisation(path300):
    # one C² spline through a 90° corner overshoots: |dξ/dl| far from 1 near it ...
    ap = build_arclength_path(path300, stop_angle_deg=180.0)
    worst = max(np.abs(np.linalg.norm(p.eval(ap.l[p.k0:p.k1 + 1], 1), axis=1) - 1).max() for p in ap.pieces)
    assert worst > 0.3
    # ... a stop and a new piece at every corner > 60° keeps |dξ/dl| ≈ 1 at every knot
    ap = build_arclength_path(path300, stop_angle_deg=60.0)
    for p in ap.pieces:
        assert np.allclose(np.linalg.norm(p.eval(ap.l[p.k0:p.k1 + 1], 1), axis=1), 1.0, atol=0.05)


def test_stop_angle_adds_stops_at_corners(path300):
    n_joint_only = len(build_arclength_path(path300, stop_angle_deg=180.0).pieces)
    n_corners = len(build_arclength_path(path300, stop_angle_deg=60.0).pieces)
    assert n_corners > n_joint_only  # the lift-off legs meet at ≈ 90° corners


@pytest.mark.parametrize("method", ["toppra", "casadi_nlp"])
def test_limits_hold_at_fine_resampling(trajs, method):
    tr = trajs[method]
    tol = 1e-3
    # the exact time law sampled at 200 Hz
    assert np.max(np.abs(tr.xi_dot_u) / tr.vel_max) <= 1 + tol
    assert np.max(np.abs(tr.xi_ddot_u) / tr.acc_max) <= 1 + tol
    # the Hermite interpolant of the knots (what a controller executes), exact extrema
    v_ext, _, a_ext, _ = hermite_extrema(tr)
    assert np.max(v_ext / tr.vel_max) <= 1 + tol
    assert np.max(a_ext / tr.acc_max) <= 1 + tol
    assert consistency_check(tr, tr.acc_max, tol).passed
    # rest to rest, and at every segment joint
    assert np.allclose(tr.xi_dot[[0, -1]], 0.0)
    joints = np.flatnonzero(np.diff(tr.segment) != 0) + 1
    assert np.allclose(tr.l_dot[joints], 0.0)
    # some limit is active somewhere (time-optimal, not just feasible)
    assert np.max(np.abs(tr.xi_dot) / tr.vel_max) > 0.99


def test_nlp_duration_within_2_percent_of_toppra(trajs):
    t_nlp, t_ref = trajs["casadi_nlp"].duration_s, trajs["toppra"].duration_s
    assert abs(t_nlp - t_ref) <= 0.02 * t_ref


def test_paper_collocation_mode_agrees_too(path300):
    robot = synthetic_robot()
    p = {"discretization": "collocation", "rate_hz": 5.0}
    a = run_stage(ToppraTimeParam, p, {"path": path300, "robot": robot})["trajectory"]
    b = run_stage(CasadiNlpTimeParam, {**p, "init": "toppra"}, {"path": path300, "robot": robot})["trajectory"]
    assert abs(a.duration_s - b.duration_s) <= 0.02 * a.duration_s
    assert np.max(np.abs(b.xi_ddot) / b.acc_max) <= 1 + 1e-6  # eq. (8c) at the knots


def test_uniform_copy_and_knot_mapping(trajs, path300):
    tr = trajs["toppra"]
    assert tr.t_u[0] == 0.0 and np.isclose(tr.t_u[-1], tr.duration_s)
    assert np.allclose(np.diff(tr.t_u)[:-1], 1 / 200.0)
    assert np.allclose(tr.xi_u[-1], path300.xi[-1])
    m = tr.knot >= 0
    assert np.allclose(tr.xi[m], path300.xi[tr.knot[m]])  # knots are the path rows
    assert np.all(np.diff(tr.t) > 0)


def test_single_configuration_contact_segment():
    robot = synthetic_robot()
    h = robot.home

    def at(*d):
        return h + np.r_[d, np.zeros(10 - len(d))]

    rows = [at(), at(0.05), at(0.1),  # contact 0
            at(0.1), at(0.1, 0.1),  # lift-off 1 (starts at the shared joint row)
            at(0.1, 0.1),  # contact 2: one configuration
            at(0.1, 0.1), at(0.1, 0.1, 0.1)]  # lift-off 3
    seg = [0, 0, 0, 1, 1, 2, 3, 3]
    path = CSpacePath(xi=np.asarray(rows, float), segment=np.asarray(seg), segment_kind=["contact", "liftoff"] * 2,
                      point_ids=np.array([0, 1, 2, -1, -1, 3, -1, -1]), dof_names=robot.dof_names, total_points=4)
    for cls in (ToppraTimeParam, CasadiNlpTimeParam):
        tr = run_stage(cls, {"rate_hz": 20.0}, {"path": path, "robot": robot})["trajectory"]
        k = int(np.flatnonzero(tr.knot == 4)[0])  # the single contact configuration (kept copy)
        assert tr.contact[k] == 1 and tr.l_dot[k] == 0.0
        assert np.allclose(tr.xi[k], rows[4])
        # the lift-off intervals around it are not contact
        assert not tr.contact_u[(tr.t_u > tr.t[k] + 1e-6)].any()


def test_bad_inputs_are_reported():
    robot = synthetic_robot()
    same = np.tile(robot.home, (3, 1))
    path = CSpacePath(xi=same, segment=np.zeros(3, np.int64), segment_kind=["contact"], point_ids=np.arange(3),
                      dof_names=robot.dof_names)
    with pytest.raises(InputError, match="coincide"):
        run_stage(ToppraTimeParam, {}, {"path": path, "robot": robot})
    path = synthetic_path(60, n_sweeps=2)
    path.dof_names = [*path.dof_names[:-1], "other"]
    with pytest.raises(InputError, match="differ"):
        run_stage(CasadiNlpTimeParam, {}, {"path": path, "robot": robot})
    bad = synthetic_path(60, n_sweeps=2)
    bad.segment_kind = ["contact", "flying", "contact"]
    with pytest.raises(InputError, match="flying"):
        run_stage(ToppraTimeParam, {}, {"path": bad, "robot": robot})


class TestToppraContract(StageContract):
    stage_cls = ToppraTimeParam
    params = {"rate_hz": 5.0}

    def make_inputs(self):
        return {"path": synthetic_path(80, n_sweeps=2), "robot": synthetic_robot()}


class TestCasadiNlpContract(StageContract):
    stage_cls = CasadiNlpTimeParam
    params = {"rate_hz": 5.0, "init": "profile"}

    def make_inputs(self):
        return {"path": synthetic_path(80, n_sweeps=2), "robot": synthetic_robot()}


def sparse_liftoff_path() -> CSpacePath:
    """contact sweep · an RRT-like lift-off of 3 long straight legs · contact sweep.

    The lift-off has only its 4 waypoints, like a simplified RRT-Connect path; one leg runs
    along the pitch limit, so a corner blend that overshoots leaves the position limits.
    """
    robot = synthetic_robot()
    home = robot.home.copy()
    home[4] = robot.pos_upper[4] - 0.3
    rows, seg, pid = [], [], []
    for k in range(6):
        rows.append(home + np.r_[0.05 * k, np.zeros(9)]); seg.append(0); pid.append(k)
    a = rows[-1]
    b = a + np.r_[0.0, 0.0, 0.6, 0, 0.3, 0, 0.8, 0, 0, 0]  # reaches pitch = upper limit
    c = b + np.r_[0.3, 0.0, 0.6, 0, 0.0, 0, 0.6, 0, 0, 0]  # along the limit, a 26° corner at b
    d = c + np.r_[0.6, 0.0, -1.2, 0, -0.3, 0, -1.4, 0, 0, 0]
    for q in (a, b, c, d):
        rows.append(q); seg.append(1); pid.append(-1)
    for k in range(6):
        rows.append(d + np.r_[0.05 * k, np.zeros(9)]); seg.append(2); pid.append(10 + k)
    return CSpacePath(xi=np.asarray(rows), segment=np.asarray(seg, np.int64),
                      segment_kind=["contact", "liftoff", "contact"], point_ids=np.asarray(pid, np.int64),
                      dof_names=list(robot.dof_names))


def distance_to_polyline(Q: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Euclidean distance of each row of Q to the polyline through the rows of X."""
    best = np.full(len(Q), np.inf)
    for a, b in zip(X[:-1], X[1:]):
        d = b - a
        t = np.clip((Q - a) @ d / max(d @ d, 1e-300), 0, 1)
        best = np.minimum(best, np.linalg.norm(Q - (a + t[:, None] * d), axis=1))
    return best


@pytest.mark.parametrize("cls", [ToppraTimeParam, CasadiNlpTimeParam])
def test_sparse_liftoff_trajectory_stays_on_the_checked_polyline(cls):
    """Regression: a spline through sparse RRT waypoints bulged 0.16 into an obstacle on the real scene."""
    path, robot = sparse_liftoff_path(), synthetic_robot()
    lift = path.xi[path.segment == 1]
    # the old behaviour (no densification, no deviation bound) leaves the polyline by decimetres
    ap = build_arclength_path(path, stop_angle_deg=60.0)
    old = max(float(np.max(distance_to_polyline(p.eval(np.linspace(p.l0, p.l0 + p.spline.x[-1], 400)), lift)))
              for p in ap.pieces if p.segment == 1)
    assert old > 0.03  # 48 mm
    tr = run_stage(cls, {"rate_hz": 100.0}, {"path": path, "robot": robot})["trajectory"]
    on_lift = np.isin(np.searchsorted(tr.t, tr.t_u, side="right") - 1, np.flatnonzero(tr.segment == 1))
    dev = distance_to_polyline(tr.xi_u[on_lift], lift)
    assert dev.max() <= 1e-3 + 1e-9  # max_deviation
    assert np.all(tr.xi_u <= robot.pos_upper + 1e-9) and np.all(tr.xi_u >= robot.pos_lower - 1e-9)
    # the limits hold between the nodes too: exact law (uniform copy) and the Hermite interpolant
    assert np.max(np.abs(tr.xi_dot_u) / robot.vel_max) <= 1.001 + 1e-9
    assert np.max(np.abs(tr.xi_ddot_u) / robot.acc_max) <= 1.001 + 1e-9
    v_ext, _, a_ext, _ = hermite_extrema(tr)
    assert np.max(v_ext / robot.vel_max) <= 1.001 + 1e-9
    assert np.max(a_ext / robot.acc_max) <= 1.001 + 1e-9


def test_box_excess_is_exact_and_the_builder_keeps_the_spline_inside_the_limits():
    """A path along a joint limit whose spline bulges past it between samples: the exact
    excess (roots of S') matches dense sampling, and the builder splits until it is inside."""
    from scipy.interpolate import CubicSpline

    from propcover.plugins.timeparam.spline import Piece, box_excess, polyline_deviation

    s = np.linspace(0.0, 1.0, 9)
    x = np.column_stack([s, np.minimum(0.5, 0.5 + 0.4 * np.cos(7 * s))])  # DOF 1 runs on its upper limit 0.5
    box = (np.array([-1.0, -1.0]), np.array([2.0, 0.5]))
    l = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))])
    pc = Piece(k0=0, k1=len(s) - 1, segment=0, l0=0.0, spline=CubicSpline(l, x, axis=0, bc_type="not-a-knot"))
    exact, at = box_excess(pc, box)
    dense = pc.eval(np.linspace(0.0, l[-1], 200001))
    assert exact == pytest.approx(np.max(dense[:, 1] - 0.5), abs=1e-9) and exact > 1e-4
    assert 0.0 <= at <= l[-1]
    assert exact >= polyline_deviation(pc, l, x, np.ones(2), box=box)[1]

    path = CSpacePath(xi=x, segment=np.zeros(len(x), np.int64), segment_kind=["contact"],
                      point_ids=np.arange(len(x)), dof_names=["a", "b"])
    ap = build_arclength_path(path, box=box)
    assert max(box_excess(p, box)[0] for p in ap.pieces) <= 0.0
