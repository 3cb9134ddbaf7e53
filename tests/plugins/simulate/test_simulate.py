"""simulate/mujoco and simulate/none: the contract, and physics that can fail.

The scene is a plate whose front face is the surface to clean, placed at the tool's contact
plane of the UVMS at home; the trajectory holds that pose on contact. The tool face must then
press on the plate with about the commanded force, the robot's rigid bodies must touch
nothing, and a block moved into the hull must be reported as that body's contact.
"""
from __future__ import annotations

import numpy as np
import pytest

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import build_params
from propcover.core.registry import REGISTRY
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.simulate.artifacts import Simulation
from propcover.plugins.simulate.decompose import convex_pieces, mesh_volume
from propcover.plugins.simulate.mujoco_sim import MujocoParams, MujocoSimulate
from propcover.plugins.simulate.none import NoSimulate
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.verify.artifacts import VerifyReport


def _robot():
    return run_stage(REGISTRY.get("robot", "uvms"), {}, {"surfaces": SurfaceSet.empty()})["robot"]


def _box(centre: np.ndarray, axes: np.ndarray, half: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """A box mesh (V, F) with the given centre, rotation (columns = its axes) and half extents."""
    import trimesh

    T = np.eye(4)
    T[:3, :3], T[:3, 3] = axes, centre
    m = trimesh.creation.box(extents=2 * np.asarray(half), transform=T)
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def _frame(sigma: np.ndarray) -> np.ndarray:
    """A rotation whose first column is ``sigma``."""
    a = np.array([0.0, 0.0, 1.0]) if abs(sigma[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(sigma, a)
    u /= np.linalg.norm(u)
    return np.column_stack([sigma, u, np.cross(sigma, u)])


def plate_scene(robot, xi: np.ndarray, gap_m: float = 0.0, block_in_hull: bool = False):
    """(surfaces, obstacles): a 30 × 30 × 2 cm plate whose front face is ``gap_m`` beyond the
    tool's contact plane at ``xi`` (its front face, gridded, is the surface to clean)."""
    from propcover.plugins.robot.kinematics import Kinematics

    p, sigma = Kinematics(robot).tool_pose(xi)
    R = _frame(sigma)
    front = p + gap_m * sigma
    V, F = _box(front + 0.01 * sigma, R, (0.01, 0.15, 0.15))
    n = 6  # the front face as a 6 × 6 grid of squares
    s = np.linspace(-0.15, 0.15, n + 1)
    uu, vv = np.meshgrid(s, s, indexing="ij")
    SV = front + uu.reshape(-1, 1) * R[:, 1] + vv.reshape(-1, 1) * R[:, 2]
    SF = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            SF += [[a, b, c], [a, c, d]]
    SF = np.array(SF, np.int64)
    # the face normal must point toward the tool (−σ_t): flip if needed
    fn = np.cross(SV[SF[0, 1]] - SV[SF[0, 0]], SV[SF[0, 2]] - SV[SF[0, 0]])
    if fn @ sigma > 0:
        SF = SF[:, [0, 2, 1]]
    names, verts, faces = ["plate"], [V], [F]
    if block_in_hull:  # a block reaching 2 cm into the back of the hull box (hull centre at the vehicle origin)
        BV, BF = _box(np.array([-0.3555 - 0.05 + 0.02, 0.0, 0.0]), np.eye(3), (0.05, 0.05, 0.05))
        names, verts, faces = names + ["block"], verts + [BV], faces + [BF]
    surfaces = SurfaceSet(names=["plate_face"], vertices=[SV], faces=[SF], root_vertices=[np.zeros(0, np.int64)])
    obstacles = ObstacleSet(names=names, vertices=verts, faces=faces, no_go=[])
    return surfaces, obstacles


def hold_trajectory(robot, xi: np.ndarray, duration_s: float = 1.0, rate_hz: float = 50.0,
                    contact: bool = True) -> Trajectory:
    """ξ held constant for ``duration_s``, all of it on contact (or all of it a lift-off)."""
    n = len(xi)
    tu = np.linspace(0.0, duration_s, int(round(duration_s * rate_hz)) + 1)
    M = len(tu)
    z = np.zeros((2, n))
    return Trajectory(
        method="hold", dof_names=list(robot.dof_names), t=np.array([0.0, duration_s]), xi=np.tile(xi, (2, 1)),
        xi_dot=z, xi_ddot=z, contact=np.full(2, int(contact), np.int8), segment=np.zeros(2, np.int64), knot=np.arange(2),
        l=np.zeros(2), l_dot=np.zeros(2), l_ddot=np.zeros(2), piece=np.zeros(2, np.int64), duration_s=duration_s,
        rate_hz=rate_hz, t_u=tu, xi_u=np.tile(xi, (M, 1)), xi_dot_u=np.zeros((M, n)), xi_ddot_u=np.zeros((M, n)),
        contact_u=np.full(M, int(contact), np.int8), floating_base=True, vehicle_frame=robot.vehicle_frame,
        pos_lower=robot.pos_lower, pos_upper=robot.pos_upper, vel_max=robot.vel_max, acc_max=robot.acc_max,
        limit_scale=1.0)


def _inputs(gap_m: float = 0.0, block_in_hull: bool = False, duration_s: float = 1.0, contact: bool = True):
    robot = _robot()
    xi = np.asarray(robot.home, float)
    surfaces, obstacles = plate_scene(robot, xi, gap_m, block_in_hull)
    return {"trajectory": hold_trajectory(robot, xi, duration_s, contact=contact), "robot": robot, "surfaces": surfaces,
            "obstacles": obstacles, "report": _report(passed=True)}


def _report(passed: bool) -> VerifyReport:
    return VerifyReport(passed=passed, failed=[] if passed else ["collision_exact"], checks=[], exact={}, metrics={},
                        tool_t=np.zeros(0), tool_p=np.zeros((0, 3)), tool_axis=np.zeros((0, 3)),
                        tool_contact=np.zeros(0, np.int8), sphere_centers=np.zeros((0, 1, 3)), sphere_radius=np.ones(1))


class TestMujocoContract(StageContract):
    stage_cls = MujocoSimulate
    params = {"duration_s": 0.5, "coverage_samples": 2000}

    def make_inputs(self):
        return _inputs(duration_s=0.5)


class TestNoneContract(StageContract):
    stage_cls = NoSimulate
    params = {}

    def make_inputs(self):
        return _inputs(duration_s=0.5)


def test_none_writes_nothing(tmp_path):
    out = run_stage(NoSimulate, {}, _inputs(duration_s=0.2))
    assert out["simulation"].simulated is False
    from propcover.plugins.simulate.export import write_simulation

    assert write_simulation(out["simulation"], tmp_path) == [] and not any(tmp_path.iterdir())


@pytest.mark.parametrize("controller", ["computed_torque", "pid"])
def test_the_tool_presses_on_the_plate_and_nothing_else_touches(controller):
    sim: Simulation = run_stage(MujocoSimulate, {"duration_s": 2.0, "coverage_samples": 4000, "controller": controller},
                                _inputs(duration_s=2.0))["simulation"]
    m = sim.metrics
    assert sim.simulated and len(sim.t) == 101  # 50 Hz over 2 s, both ends
    assert m["sim_contact_time_share"] >= 0.95
    # after the first 0.5 s the face rests on the plate: the normal force balances the commanded 5 N
    late = sim.t > 0.5
    assert np.all(sim.in_contact[late] == 1)
    assert np.median(sim.normal_force_n[late]) == pytest.approx(5.0, rel=0.3)
    assert m["sim_robot_obstacle_contacts"] == 0 and m["sim_contact_face_obstacle_contacts"] == 0
    assert m["sim_tool_position_error_rms_cm"] < 0.5 and m["sim_tool_orientation_error_max_deg"] < 2.0
    # the disk on the plate sweeps about its own area: π r² of the 0.09 m² face
    assert m["sim_area_coverage"] == pytest.approx(np.pi * 0.05 ** 2 / 0.09, abs=0.05)
    assert 0 < m["sim_peak_thrust_ratio"] < 1 and 0 < m["sim_peak_joint_effort_ratio"] < 1
    # the simulated states start on the reference
    assert np.allclose(sim.xi[0], sim.xi_ref[0], atol=1e-9) and sim.tool_pos_err_m[0] < 1e-9


def test_a_plate_out_of_reach_is_not_touched():
    sim = run_stage(MujocoSimulate, {"duration_s": 1.0, "coverage_samples": 2000}, _inputs(gap_m=0.03))["simulation"]
    assert sim.metrics["sim_contact_time_share"] == 0.0 and sim.in_contact.sum() == 0
    assert sim.metrics["sim_area_coverage"] == 0.0


def test_a_block_in_the_hull_is_reported_with_the_body_named():
    sim = run_stage(MujocoSimulate, {"duration_s": 0.5, "coverage_samples": 2000},
                    _inputs(block_in_hull=True, duration_s=0.5))["simulation"]
    assert sim.metrics["sim_robot_obstacle_contacts"] >= 1
    pairs = {(c["robot"], c["scene"]) for c in sim.obstacle_contacts}
    assert ("base_link", "block") in pairs
    hit = next(c for c in sim.obstacle_contacts if c["robot"] == "base_link")
    assert hit["first_t_s"] == 0.0 and hit["max_depth_m"] > 0.01


def test_holding_still_in_still_water_and_in_a_current():
    """No contact, no motion: in still water the robot stays on the reference; a 0.3 m/s current
    pushes it off until the integral term catches up."""
    rms = []
    for current in (0.0, 0.3):
        sim = run_stage(MujocoSimulate, {"duration_s": 3.0, "coverage_samples": 1000, "current_m_s": [current, 0.0, 0.0]},
                        _inputs(gap_m=0.05, duration_s=3.0, contact=False))["simulation"]
        rms.append(sim.metrics["sim_tool_position_error_rms_cm"])
    assert rms[0] < 1e-3
    assert rms[1] > 0.05


def test_computed_torque_tracks_at_least_as_well_on_the_plate():
    common = {"duration_s": 2.0, "coverage_samples": 1000}
    pid = run_stage(MujocoSimulate, {**common, "controller": "pid"}, _inputs(duration_s=2.0))["simulation"].metrics
    ct = run_stage(MujocoSimulate, {**common, "controller": "computed_torque"}, _inputs(duration_s=2.0))[
        "simulation"].metrics
    assert ct["sim_contact_time_share"] >= 0.95
    assert ct["sim_tool_position_error_rms_cm"] <= pid["sim_tool_position_error_rms_cm"] + 0.05


def test_bad_params_and_inputs_are_named():
    with pytest.raises(ConfigError, match="current_m_s"):
        build_params(MujocoParams, {"current_m_s": [0.1, 0.0]}, "simulate")
    with pytest.raises(ConfigError, match="link_masses_kg"):
        build_params(MujocoParams, {"link_masses_kg": {"base_link": -1.0}}, "simulate")
    with pytest.raises(InputError, match="failed verification \\(collision_exact\\)"):
        run_stage(MujocoSimulate, {"duration_s": 0.1}, {**_inputs(duration_s=0.2), "report": _report(passed=False)})
    with pytest.raises(InputError, match="no_such_link"):
        run_stage(MujocoSimulate, {"duration_s": 0.1, "link_masses_kg": {"no_such_link": 1.0}}, _inputs(duration_s=0.2))


def test_convex_pieces_of_a_box_and_of_a_sheet():
    V, F = _box(np.zeros(3), np.eye(3), (0.1, 0.2, 0.3))
    pieces = convex_pieces(V, F, 0.03)
    assert len(pieces) == 1 and mesh_volume(V, F) == pytest.approx(0.048)
    # a curved sheet (part of a cylinder of radius 0.2 m) is cut into cells, each within 1 mm of it
    a = np.linspace(0, 1.0, 30)
    z = np.linspace(0, 0.2, 10)
    A, Z = np.meshgrid(a, z, indexing="ij")
    SV = np.column_stack([0.2 * np.cos(A.ravel()), 0.2 * np.sin(A.ravel()), Z.ravel()])
    SF = []
    for i in range(29):
        for j in range(9):
            q = i * 10 + j
            SF += [[q, q + 10, q + 11], [q, q + 11, q + 1]]
    pieces = convex_pieces(SV, np.array(SF), 0.05)
    assert len(pieces) > 10
    for piece in pieces:  # every point of a hull (its face centroids too) within the sag of a 5 cm cell
        pts = np.concatenate([piece.vertices, piece.vertices[piece.faces].mean(axis=1)])
        assert np.all(np.abs(np.linalg.norm(pts[:, :2], axis=1) - 0.2) < 3e-3)
