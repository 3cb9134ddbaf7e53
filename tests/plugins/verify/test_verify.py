"""The verifier: passes real trajectories, names the check a tampered one fails, Table I metrics."""
from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

import verify_scene
from propcover.core.errors import VerificationError
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.timeparam.casadi_nlp import CasadiNlpTimeParam
from propcover.plugins.timeparam.synthetic import synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam
from propcover.plugins.verify.checks import fine_samples, hermite_eval, hermite_extrema
from propcover.plugins.verify.default import DefaultVerify, require_passed
from propcover.plugins.verify.metrics import count_sharp_turns


@pytest.fixture(scope="module")
def trajectory(path, robot):
    return run_stage(ToppraTimeParam, {"rate_hz": 10.0}, {"path": path, "robot": robot})["trajectory"]


def verify(traj, path, robot, collision, surfaces, **params):
    return run_stage(DefaultVerify, params, {"trajectory": traj, "path": path, "robot": robot,
                                             "collision": collision, "surfaces": surfaces})["report"]


def check(report, name):
    return next(c for c in report.checks if c["name"] == name)


@pytest.mark.parametrize("cls", [ToppraTimeParam, CasadiNlpTimeParam])
def test_planned_trajectories_pass(cls, path, robot, collision, surfaces):
    tr = run_stage(cls, {"rate_hz": 10.0}, {"path": path, "robot": robot})["trajectory"]
    rep = verify(tr, path, robot, collision, surfaces)
    assert rep.passed, rep.failed
    require_passed(rep)  # does not raise
    assert check(rep, "velocity")["ratio"] > 0.99  # the limits are actually reached
    m = rep.metrics
    assert 0 < m["min_obstacle_distance_cm"] < 100.0
    # the tool body behind its face stays the face gap (10 mm) off the plate it sweeps
    assert m["min_surface_distance_cm"] == pytest.approx(1.0, abs=0.05)
    assert check(rep, "surface_exact")["where"].startswith("tool_link") and "plate" in check(rep, "surface_exact")["where"]
    # the planner's spheres contain the URDF bodies: their clearance is never larger (up to the grid's error)
    assert m["min_sphere_distance_cm"] <= m["min_obstacle_distance_cm"] + 100 * collision.grid_error_m + 1e-6
    assert rep.exact["samples"] > len(tr.t)


def test_sample_moved_into_the_obstacle_is_caught(trajectory, path, robot, collision, surfaces):
    tr = copy.deepcopy(trajectory)
    k = int(np.flatnonzero(tr.segment == 1)[2])  # a lift-off knot
    tr.xi[k, 0] -= 0.9  # the hull's back end enters the box
    rep = verify(tr, path, robot, collision, surfaces, check_uniform=False)
    assert not rep.passed
    assert "collision_exact" in rep.failed
    c = check(rep, "collision_exact")
    assert abs(c["time_s"] - tr.t[k]) < 1.0 and c["value"] < 0
    assert c["where"] == "base_link_0 (base_link) to box"  # the pair is named: the hull in the box
    with pytest.raises(VerificationError, match="collision_exact"):
        require_passed(rep)


def enlarged_disk(robot, radius_m: float, front_m: float):
    """The robot with its URDF's tool disk made larger and reaching ``front_m`` along tool x
    (the planner's spheres unchanged: only the exported body differs)."""
    import re

    urdf, n = re.subn(r'<collision><origin xyz="-0.015 0 0" rpy="0 1.57079633 0"/><geometry>'
                      r'<cylinder radius="0.05" length="0.01"/></geometry></collision>',
                      f'<collision><origin xyz="{(front_m - 0.02) / 2:.6f} 0 0" rpy="0 1.57079633 0"/><geometry>'
                      f'<cylinder radius="{radius_m}" length="{front_m + 0.02:.6f}"/></geometry></collision>',
                      robot.urdf)
    assert n == 1
    return dataclasses.replace(robot, urdf=urdf)


def test_an_enlarged_tool_disk_fails_the_exact_check_with_the_pair_named(trajectory, path, robot, collision,
                                                                        surfaces):
    """The same (verified) trajectory fails once the exported disk reaches past the contact plane."""
    assert verify(trajectory, path, robot, collision, surfaces).passed
    big = enlarged_disk(robot, 0.07, 0.003)  # 7 cm radius, front 3 mm in front of the contact plane
    rep = verify(trajectory, path, big, collision, surfaces)
    assert {"surface_exact", "tool_body_margin"} <= set(rep.failed)
    c = check(rep, "surface_exact")
    assert c["value"] == pytest.approx(-0.003, abs=5e-4) and c["where"] == "tool_link_1 (tool_link) to plate"
    with pytest.raises(VerificationError, match="surface_exact: worst -0.00"):
        require_passed(rep)


def test_velocity_scaled_twice_is_caught(trajectory, path, robot, collision, surfaces):
    tr = copy.deepcopy(trajectory)
    k = int(np.argmax(np.max(np.abs(tr.xi_dot) / tr.vel_max, axis=1)))
    tr.xi_dot[k] *= 2.0
    rep = verify(tr, path, robot, collision, surfaces)
    assert "velocity" in rep.failed
    c = check(rep, "velocity")
    assert np.isclose(c["ratio"], 2.0, rtol=0.05) and np.isclose(c["time_s"], tr.t[k])
    with pytest.raises(VerificationError, match="velocity"):
        require_passed(rep)


def test_uniform_samples_are_checked_too(trajectory, path, robot, collision, surfaces):
    tr = copy.deepcopy(trajectory)
    tr.xi_ddot_u[len(tr.t_u) // 3, 1] = 3 * tr.acc_max[1]  # only the exported copy is wrong
    assert "acceleration" in verify(tr, path, robot, collision, surfaces).failed
    assert verify(tr, path, robot, collision, surfaces, check_uniform=False).passed


def test_tool_leaving_the_surface_is_caught(trajectory, path, robot, collision, surfaces):
    tr = copy.deepcopy(trajectory)
    k = int(np.flatnonzero((tr.segment == 0) & (tr.knot >= 0))[4])  # a contact knot
    tr.xi[k, 0] -= 0.02  # tool 2 cm off the plate
    rep = verify(tr, path, robot, collision, surfaces, check_uniform=False)
    assert "contact_position" in rep.failed
    assert check(rep, "contact_position")["value"] == pytest.approx(0.02, abs=1e-4)


def test_position_limit_violation_is_caught(trajectory, path, robot, collision, surfaces):
    tr = copy.deepcopy(trajectory)
    tr.xi_u[5, 3] = robot.pos_upper[3] + 0.1
    rep = verify(tr, path, robot, collision, surfaces)
    assert "position" in rep.failed and check(rep, "position")["where"] == "roll"


def test_metrics(trajectory, path, robot, collision, surfaces):
    rep = verify(trajectory, path, robot, collision, surfaces)
    m = rep.metrics
    # tool: 0.5 m + 0.5 m on the plate; lift-off 0.2 back, 0.15 down, 0.2 in
    assert m["tool_path_length_contact_m"] == pytest.approx(1.0, abs=1e-3)
    assert m["liftoff_path_length_m"] == pytest.approx(0.55, abs=1e-3)
    assert m["tool_path_length_m"] == pytest.approx(1.55, abs=2e-3)
    assert m["sharp_turns"] == 0 and m["lift_offs"] == 1 and m["contact_segments"] == 2
    assert m["components"] == -1  # the synthetic path does not say (CSpacePath.n_components default)
    assert (m["covered_points"], m["total_points"]) == (22, 25)
    assert m["trajectory_time_s"] == pytest.approx(trajectory.duration_s)
    # the time split covers the trajectory; the lift-off (0.55 m) is not instantaneous
    assert m["contact_time_s"] + m["liftoff_time_s"] == pytest.approx(trajectory.duration_s, rel=1e-6)
    assert 0 < m["liftoff_time_s"] < m["trajectory_time_s"] and m["contact_time_s"] > 0
    closest = rep.exact["closest"][0]
    assert min(m["min_obstacle_distance_cm"], m["min_surface_distance_cm"]) == pytest.approx(100 * closest["distance_m"])
    assert m["verified"] is True
    # two 0.5 m strokes 0.15 m apart with r_t = 0.05 m: 2·(2 r L + π r²) on the 2.5 m × 1.5 m plate
    r = robot.tool_radius_m
    assert m["area_coverage"] == pytest.approx(2 * (2 * r * 0.5 + np.pi * r ** 2) / 3.75, rel=0.05)
    json.dumps(rep.metrics)


def test_export(trajectory, path, robot, collision, surfaces, tmp_path):
    rep = verify(trajectory, path, robot, collision, surfaces)
    files = DefaultVerify().export({"report": rep}, tmp_path)
    assert {f.name for f in files} == {"metrics.json", "verification.json", "tool_path.csv", "verify_tool_path.png"}
    csv = np.loadtxt(tmp_path / "tool_path.csv", delimiter=",", skiprows=1)
    assert (tmp_path / "tool_path.csv").read_text().splitlines()[0] == "t,x,y,z,contact"
    assert np.allclose(csv[:, 1:4], rep.tool_p, atol=1e-6) and np.array_equal(csv[:, 4], rep.tool_contact)
    assert json.loads((tmp_path / "metrics.json").read_text())["verified"] is True
    doc = json.loads((tmp_path / "verification.json").read_text())
    assert doc["passed"] and {c["name"] for c in doc["checks"]} >= {"velocity", "collision_exact", "surface_exact",
                                                                  "tool_body_margin", "no_go", "contact_position"}


def test_sharp_turns_rule():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    assert count_sharp_turns(square) == 2
    line = np.column_stack([np.linspace(0, 1, 50), np.zeros(50), np.zeros(50)])
    jitter = line + np.random.default_rng(0).normal(scale=1e-4, size=line.shape) * [0, 1, 0]
    dense = np.repeat(line, 2, axis=0)  # repeated points
    assert count_sharp_turns(line) == 0 and count_sharp_turns(dense) == 0
    sub_mm = np.vstack([line[:25], line[24] + [0, 4e-4, 0], line[25:]])  # a 0.4 mm side step
    assert count_sharp_turns(sub_mm) == 0
    assert count_sharp_turns(jitter) == 0
    gentle = np.array([[0, 0, 0], [1, 0, 0], [2, np.tan(np.radians(25)), 0]], float)
    assert count_sharp_turns(gentle) == 0 and count_sharp_turns(gentle, threshold_deg=20) == 1


def test_hermite_extrema_are_exact():
    tr = run_stage(ToppraTimeParam, {"rate_hz": 5.0}, {"path": synthetic_path(80, n_sweeps=2),
                                                      "robot": synthetic_robot()})["trajectory"]
    v_ext, _, a_ext, _ = hermite_extrema(tr)
    E = len(tr.t) - 1
    s = np.linspace(0, 1, 401)
    idx = np.repeat(np.arange(E), len(s))
    _, v, a = hermite_eval(tr, idx, np.tile(s, E))
    v_dense = np.abs(v).reshape(E, len(s), -1).max(axis=1)
    a_dense = np.abs(a).reshape(E, len(s), -1).max(axis=1)
    assert np.all(v_ext >= v_dense - 1e-12) and np.allclose(v_ext, v_dense, atol=1e-6)
    assert np.allclose(a_ext, a_dense, atol=1e-12)
    fs = fine_samples(tr, 50.0)
    assert np.isclose(fs.t[0], 0.0) and np.isclose(fs.t[-1], tr.duration_s) and np.all(np.diff(fs.t) >= 0)
    assert np.allclose(fs.xi[-1], tr.xi[-1])


class TestVerifyContract(StageContract):
    stage_cls = DefaultVerify
    params = {"rate_hz": 10.0}

    def make_inputs(self):
        robot = verify_scene.uvms()
        path = verify_scene.sweep_path(robot)
        tr = run_stage(ToppraTimeParam, {"rate_hz": 5.0}, {"path": path, "robot": robot})["trajectory"]
        if not hasattr(TestVerifyContract, "_col"):
            TestVerifyContract._col = verify_scene.collision(robot)
        return {"trajectory": tr, "path": path, "robot": robot, "collision": TestVerifyContract._col,
                "surfaces": verify_scene.surfaces(robot)}


def test_exact_checks_over_the_process_pool_give_the_serial_report(trajectory, path, robot, collision, surfaces):
    """The knots' and the uniform samples' exact checks run side by side over the pool (each
    builds its own coal checker in its worker); the report must be the serial one."""
    from propcover.core.executors import make_executor

    ex = make_executor("process", 2)
    try:
        pooled = run_stage(DefaultVerify, {}, {"trajectory": trajectory, "path": path, "robot": robot,
                                               "collision": collision, "surfaces": surfaces}, executor=ex)["report"]
    finally:
        ex.close()
    serial = verify(trajectory, path, robot, collision, surfaces)
    assert pooled.exact == serial.exact and pooled.checks == serial.checks and pooled.passed
