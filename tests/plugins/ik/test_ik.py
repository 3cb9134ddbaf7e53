"""IK sampling and propagation: contract, independent validity of every solution, reasons, workers."""
from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

from propcover.core.artifacts import content_digest
from propcover.core.executors import ProcessExecutor
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.collision.checker import CollisionChecker
from propcover.plugins.collision.geometry import nogo_signed_distance
from propcover.plugins.ik.artifacts import COLLISION, NO_GO, NO_IK, REASONS, IKFamilies
from propcover.plugins.ik.problem import IKValidator, drop_near_duplicates, state_distance, vehicle_seed
from propcover.plugins.ik.propagate import q_samples
from propcover.plugins.ik.solvers import CasadiIKSolver, DLSIKSolver
from propcover.plugins.ik.stages import BatchedDLSIK, CasadiIpoptIK
from propcover.plugins.robot.kinematics import Kinematics

from .ik_scene import ik_scene

M_SAM = 6


@functools.lru_cache(maxsize=None)
def scene():
    return ik_scene()


@functools.lru_cache(maxsize=None)
def result(name: str) -> IKFamilies:
    cls = {"casadi_ipopt": CasadiIpoptIK, "batched_dls": BatchedDLSIK}[name]
    return run_stage(cls, {"m_sam": M_SAM}, scene()[0])["ik"]


class TestCasadiContract(StageContract):
    stage_cls = CasadiIpoptIK
    params = {"m_sam": 3}

    def make_inputs(self):
        return dict(scene()[0])


class TestDLSContract(StageContract):
    stage_cls = BatchedDLSIK
    params = {"m_sam": 3}

    def make_inputs(self):
        return dict(scene()[0])


def independent_check(inputs, ik: IKFamilies) -> None:
    """(2b)–(2e), limits, no-go and d_O > 0 of every solution, with pinocchio's own FK."""
    robot, samples = inputs["robot"], inputs["samples"]
    model = pin.buildModelFromXML(robot.urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    ft, fv = model.getFrameId(robot.tool_frame), model.getFrameId(robot.vehicle_frame)
    fids = [model.getFrameId(f) for f in robot.sphere_frame]
    checker = CollisionChecker(inputs["collision"], robot)
    for xi, j in zip(ik.configs, ik.point):
        quat = pin.Quaternion(pin.rpy.rpyToMatrix(*xi[3:6]))
        q = np.r_[xi[:3], quat.x, quat.y, quat.z, quat.w, xi[6:]]
        pin.framesForwardKinematics(model, data, q)
        T, V = data.oMf[ft], data.oMf[fv]
        p_a, n_a = samples.points[j], samples.normals[j]
        assert np.linalg.norm(T.translation - p_a) <= ik.tau_p_m  # (2b)
        assert abs(T.rotation[:, 0] @ n_a + 1) <= ik.tau_o  # (2c)
        assert np.all(xi >= robot.pos_lower - 1e-9) and np.all(xi <= robot.pos_upper + 1e-9)  # (2d)
        assert V.rotation[:, 0] @ (T.translation - V.translation) >= robot.d_safe_m - 1e-9  # (2e)
        centres = np.array([data.oMf[f].act(c) for f, c in zip(fids, robot.sphere_center)])
        assert np.all(nogo_signed_distance(centres, inputs["collision"].no_go) - robot.sphere_radius > 0)
    assert np.all(checker.d_O(ik.configs) > 0)


@pytest.mark.parametrize("name", ["casadi_ipopt", "batched_dls"])
def test_every_solution_is_valid_by_an_independent_check(name):
    inputs, _ = scene()
    ik = result(name)
    assert len(ik.configs) > 0
    independent_check(inputs, ik)


@pytest.mark.parametrize("name", ["casadi_ipopt", "batched_dls"])
def test_families_are_complete_and_ordered(name):
    inputs, info = scene()
    ik = result(name)
    labels = ik.labels
    for c in range(len(ik.exemplars)):
        pts = ik.cluster_points(c)
        assert pts[0] == ik.exemplars[c] and set(pts) == set(np.flatnonzero(labels == c))
        F = ik.families_of(c)
        assert F.shape == (ik.n_families[c], len(pts), 10)
        rows = np.flatnonzero(ik.cluster == c)
        assert np.array_equal(ik.point[rows].reshape(ik.n_families[c], -1), np.tile(pts, (ik.n_families[c], 1)))
        # family k at a point is the propagation of family k at the exemplar: it is its closest
        if ik.n_families[c] > 1 and len(pts) > 1:
            d = np.linalg.norm(F[:, 1:, None, :] - F[None, :, 0, :][:, None], axis=-1)  # (k, j, k')
            assert np.mean(np.argmin(d, axis=-1) == np.arange(F.shape[0])[:, None]) > 0.9
    # removed points: exactly the unlabelled ones, each once
    assert np.array_equal(np.sort(ik.removed), np.flatnonzero(labels < 0))
    assert len(ik.removed_reason) == len(ik.removed)
    # κ and E_C are consistent with the adjacency of the kept points
    e = inputs["adjacency"].edges
    for a, b in ik.exemplar_edges:
        assert np.any((labels[e[:, 0]] == a) & (labels[e[:, 1]] == b) | (labels[e[:, 0]] == b) & (labels[e[:, 1]] == a))
        assert ik.kappa[a] == ik.kappa[b]
    assert ik.n_components == len(set(ik.kappa.tolist()))


@pytest.mark.parametrize("name", ["casadi_ipopt", "batched_dls"])
def test_unreachable_points_are_removed_with_reasons(name):
    inputs, info = scene()
    ik = result(name)
    reason = dict(zip(ik.removed.tolist(), ik.removed_reason.tolist()))
    assert reason[info["far"]] == NO_IK  # far outside the vehicle workspace: never raises
    for j in info["back"]:
        assert reason[j] == NO_GO  # the robot would sit in the no-go halfspace
    front_removed = [j for j in info["front"] if j in reason]
    assert front_removed and all(reason[j] == COLLISION for j in front_removed)  # behind the block
    # the upper-right part is blocked; the lower-left part is kept
    assert ik.labels[0] >= 0 and ik.labels[4] >= 0
    assert ik.reason_names == REASONS


def test_promotion_and_split_happen_in_the_blocked_cluster():
    ik = result("batched_dls")
    assert ik.stats["promotions"] >= 1  # input cluster 1's exemplar sits behind the block
    assert set(ik.source_cluster.tolist()) == {0, 1}


def test_one_and_two_workers_give_identical_results():
    inputs, _ = scene()
    serial = run_stage(BatchedDLSIK, {"m_sam": 3}, inputs)
    ex = ProcessExecutor(2)
    try:
        par = run_stage(BatchedDLSIK, {"m_sam": 3}, inputs, executor=ex)
    finally:
        ex.close()
    assert content_digest(serial["ik"]) == content_digest(par["ik"])


def test_vehicle_seed_puts_the_tool_on_the_target_and_keeps_the_vehicle_level():
    robot = scene()[0]["robot"]
    kin = Kinematics(robot)
    Q = q_samples(robot, 50, 1)
    rng = np.random.default_rng(2)
    P = rng.uniform(-1, 1, (50, 3))
    N = rng.normal(size=(50, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    X = vehicle_seed(kin, Q, P, N)
    p, n = kin.tool_pose(X)
    assert np.abs(p - P).max() < 1e-12 and np.abs(n + N).max() < 1e-12
    assert np.allclose(X[:, 6:], Q)
    # no other rotation about the tool axis makes the vehicle more level
    from propcover.plugins.robot.chain import rpy_matrix

    up = rpy_matrix(X[:, 3:6])[:, 2, 2]
    for psi in np.linspace(0, 2 * np.pi, 13)[1:-1]:
        Y = X.copy()
        # rotate the whole robot about the tool axis through p_t by ψ and compare the vehicle z
        from scipy.spatial.transform import Rotation

        for b in range(len(X)):
            Rr = Rotation.from_rotvec(psi * n[b]).as_matrix()
            R = Rr @ rpy_matrix(X[b:b + 1, 3:6])[0]
            Y[b, :3] = Rr @ (X[b, :3] - p[b]) + p[b]
            Y[b, 3:6] = Rotation.from_matrix(R).as_euler("xyz")
        assert np.all(rpy_matrix(Y[:, 3:6])[:, 2, 2] <= up + 1e-9)


def test_near_duplicates_use_wrapped_angles():
    kin = Kinematics(scene()[0]["robot"])
    a = np.zeros(10)
    b = a.copy()
    b[5] = 2 * np.pi + 0.01  # yaw differs by a full turn: the same state
    c = a.copy()
    c[0] = 0.2
    assert state_distance(kin, a, b) == pytest.approx(0.01)
    assert list(drop_near_duplicates(kin, np.stack([a, b, c]), 0.05)) == [0, 2]


def test_unreachable_target_does_not_raise_in_either_solver():
    inputs, _ = scene()
    robot = inputs["robot"]
    kin = Kinematics(robot)
    checker = CollisionChecker(inputs["collision"], robot, kinematics=kin)
    val = IKValidator(checker, 0.005, 0.2)
    P, N = np.array([[9.0, 9.0, 9.0]]), np.array([[0.0, 0.0, 1.0]])
    X0 = np.tile(robot.home, (1, 1))
    W = np.ones((1, 10))
    for solver in (CasadiIKSolver.cached(kin), DLSIKSolver(kin)):
        X = solver.solve(P, N, X0, X0, W)
        assert np.all(np.isfinite(X)) and val.check(X, P, N).code[0] == NO_IK


def test_rerun_logging(tmp_path):
    import rerun as rr

    from propcover.plugins.robot.uvms import UVMSRobot

    rec = rr.RecordingStream("propcover-test", recording_id="ik")
    rec.save(str(tmp_path / "ik.rrd"))
    ik = result("batched_dls")
    BatchedDLSIK().log({"ik": ik}, rec, "ik")
    UVMSRobot().log({"robot": scene()[0]["robot"]}, rec, "robot")
    rec.flush()
    assert len(ik.ghost_centers) == len(ik.ghost_cluster) > 0
    assert (tmp_path / "ik.rrd").stat().st_size > 1000


# ---- continuity of the families (yaw chart, tool spin) ---------------------------------------------
PLATE_YAW_CENTER = 0.0  # the plate scene's vehicle faces +x (yaw ≈ 0): centre the yaw window there


@functools.lru_cache(maxsize=None)
def open_scene():
    """The plate scene without the block (which really cuts the straight line between the exemplars)."""
    return ik_scene(pillar=False)


@functools.lru_cache(maxsize=None)
def continuous_result() -> IKFamilies:
    return run_stage(BatchedDLSIK, {"m_sam": 12, "yaw_center_rad": PLATE_YAW_CENTER}, open_scene()[0])["ik"]


def test_wrap_yaw_keeps_the_physical_state_and_lands_in_the_window():
    from propcover.plugins.ik.problem import wrap_yaw, wrap_yaw_near

    kin = Kinematics(scene()[0]["robot"])
    rng = np.random.default_rng(3)
    X = rng.uniform(np.maximum(kin.lower, -3), np.minimum(kin.upper, 3), (40, 10))
    X[:, 5] = rng.uniform(-2 * np.pi, 2 * np.pi, 40)
    for c in (0.0, np.pi, -1.0):
        Y = wrap_yaw(kin, X, c)
        assert np.all(Y[:, 5] >= c - np.pi) and np.all(Y[:, 5] < c + np.pi)
        assert np.allclose(kin.sphere_centers(Y), kin.sphere_centers(X), atol=1e-9)
        assert np.array_equal(np.delete(Y, 5, axis=1), np.delete(X, 5, axis=1))
    Z = wrap_yaw_near(kin, X + [0, 0, 0, 0, 0, 2 * np.pi, 0, 0, 0, 0], X)
    assert np.allclose(Z, X)


def test_tool_spin_dof_is_the_wrist_roll_and_is_seeded_mid_range():
    from propcover.plugins.ik.problem import tool_spin_dofs

    robot = scene()[0]["robot"]
    kin = Kinematics(robot)
    spin = tool_spin_dofs(kin)
    assert [robot.dof_names[i] for i in spin] == ["axis_b"]
    Q = q_samples(robot, 20, 0, fixed=spin - 6)
    mid = 0.5 * (robot.pos_lower[9] + robot.pos_upper[9])
    assert np.all(Q[:, 3] == mid)
    assert np.array_equal(Q[:, :3], q_samples(robot, 20, 0)[:, :3])  # the other joints' draws are unchanged
    # the wrist roll moves neither k_t nor σ_t
    X = np.tile(robot.home, (5, 1))
    X[:, 9] = np.linspace(0.1, 6.0, 5)
    p, n = kin.tool_pose(X)
    assert np.ptp(p, axis=0).max() < 1e-9 and np.ptp(n, axis=0).max() < 1e-8


def test_families_live_in_the_yaw_window_and_keep_the_wrist_roll():
    inputs, _ = open_scene()
    ik = continuous_result()
    independent_check(inputs, ik)  # the chart change does not loosen any check
    mid = 0.5 * (inputs["robot"].pos_lower[9] + inputs["robot"].pos_upper[9])
    for c in range(len(ik.exemplars)):
        F = ik.families_of(c)  # (M, L, n)
        yaw_ex = F[:, 0, 5]
        assert np.all(yaw_ex >= PLATE_YAW_CENTER - np.pi) and np.all(yaw_ex < PLATE_YAW_CENTER + np.pi)
        assert np.all(np.abs(F[:, :, 5] - yaw_ex[:, None]) < 1.0)  # each family stays on its exemplar's branch
        assert np.abs(F[:, :, 9] - mid).max() < 0.05  # the redundant wrist roll stays at its seed


def test_neighbouring_exemplars_have_close_linearly_connected_families():
    from propcover.motion.connect import Connector, ConnectorSettings

    inputs, _ = open_scene()
    ik = continuous_result()
    robot, s = inputs["robot"], inputs["samples"]
    kin = Kinematics(robot)
    con = Connector(kin, CollisionChecker(inputs["collision"], robot, kinematics=kin), ConnectorSettings())
    assert len(ik.exemplar_edges) >= 1
    for i, j in ik.exemplar_edges:
        Fi, Fj = ik.families_of(i)[:, 0], ik.families_of(j)[:, 0]
        a, b = (g.ravel() for g in np.meshgrid(np.arange(len(Fi)), np.arange(len(Fj)), indexing="ij"))
        d = np.linalg.norm(Fi[a] - Fj[b], axis=1)
        gap = np.linalg.norm(s.points[ik.exemplars[i]] - s.points[ik.exemplars[j]])
        # the same arm seed at both exemplars: the vehicle moves about as far as the tool, the arm barely
        assert d.min() <= 2.0 * gap + 0.05, (i, j, d.min(), gap)
        k = int(np.argmin(d))
        B = lambda x: x[None]  # noqa: E731
        assert con.f_lin(B(Fi[a[k]]), B(Fj[b[k]]), B(s.points[ik.exemplars[i]]), B(s.normals[ik.exemplars[i]]),
                         B(s.points[ik.exemplars[j]]), B(s.normals[ik.exemplars[j]]))[0]


def test_yaw_window_outside_the_robot_limits_is_a_config_error():
    from propcover.core.errors import ConfigError

    with pytest.raises(ConfigError, match="yaw_center_rad"):
        run_stage(BatchedDLSIK, {"m_sam": 2, "yaw_center_rad": 6.0}, scene()[0])


def test_neighbour_seeding_adds_valid_complete_families():
    inputs, _ = open_scene()
    params = {"m_sam": 6, "yaw_center_rad": PLATE_YAW_CENTER, "dup_tol": 0.0}  # no de-duplication: imports kept
    base = run_stage(BatchedDLSIK, params, inputs)["ik"]
    ik = run_stage(BatchedDLSIK, {**params, "neighbour_rounds": 1, "neighbour_gap": 0.0}, inputs)["ik"]
    assert ik.stats["neighbour_families"] > 0
    # seeds closer than neighbour_gap to a family of the cluster are not used: none this far apart
    far = run_stage(BatchedDLSIK, {**params, "neighbour_rounds": 1, "neighbour_gap": 1e3}, inputs)["ik"]
    assert far.stats["neighbour_families"] == 0 and np.array_equal(far.n_families, base.n_families)
    assert np.array_equal(ik.labels, base.labels)  # clusters and points are unchanged
    assert ik.stats["neighbour_families"] == int(ik.n_families.sum() - base.n_families.sum())
    assert np.all(ik.n_families >= base.n_families)
    independent_check(inputs, ik)
    for c in range(len(ik.exemplars)):  # the Q_sam families come first, unchanged
        assert np.array_equal(ik.families_of(c)[:base.n_families[c]], base.families_of(c))


# ---- issue #20: no valid IK anywhere is one clear error, not an empty result ---------------
def test_no_valid_ik_anywhere_is_one_input_error_with_the_commonest_reason():
    from propcover.core.errors import InputError
    from propcover.plugins.robot.uvms import UVMSParams, build_uvms_spec

    n = len(scene()[0]["samples"])
    # d_safe just above the clearance the arm can give: solutions exist but break (2e)
    inputs = dict(scene()[0], robot=build_uvms_spec(UVMSParams(d_safe_m=0.8)))
    with pytest.raises(InputError, match=rf"no sample point has a valid IK solution \({n} of {n} points removed; "
                                         r"most often clearance, at 27 point\(s\); no_ik: 1\).*lower the robot's "
                                         r"d_safe_m"):
        run_stage(BatchedDLSIK, {"m_sam": 2, "neighbour_rounds": 0}, inputs)
    # d_safe beyond the tool's reach: (2e) is infeasible in every solve, and the message says so
    inputs = dict(scene()[0], robot=build_uvms_spec(UVMSParams(d_safe_m=1.0)))
    with pytest.raises(InputError, match=r"most often no_ik.*d_safe = 1 m of eq. \(2e\) is more than the tool "
                                         r"reaches \(0.90 m\), so \(2e\) never holds"):
        run_stage(BatchedDLSIK, {"m_sam": 2, "neighbour_rounds": 0}, inputs)


def test_points_all_out_of_reach_stop_before_any_solve():
    from propcover.core.errors import InputError
    from propcover.plugins.ik import stages

    inputs = dict(scene()[0])
    s = inputs["samples"]
    far = type(s)(**{**s.__dict__, "points": s.points + np.array([50.0, 0.0, 0.0])})
    calls = []
    orig = stages.solve_cluster
    stages.solve_cluster = lambda *a, **k: calls.append(1) or orig(*a, **k)
    try:
        with pytest.raises(InputError, match=r"all 28 points are out of the robot's reach, 4[0-9.]+ m or more"):
            run_stage(BatchedDLSIK, {"m_sam": 2}, dict(inputs, samples=far))
    finally:
        stages.solve_cluster = orig
    assert calls == []


def test_tool_reach_bounds_every_tool_position():
    robot = scene()[0]["robot"]
    kin = Kinematics(robot)
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(robot.pos_lower), np.asarray(robot.pos_upper)
    xi = lo + (hi - lo) * rng.random((2000, len(lo)))
    p, _ = kin.tool_pose(xi)
    root = xi[:, :3]  # floating base: the root link's origin
    from propcover.plugins.ik.stages import tool_reach_m

    assert np.linalg.norm(p - root, axis=1).max() <= tool_reach_m(kin) + 1e-9


def test_family_cap_keeps_the_farthest_apart_and_follows_the_dof_count():
    from propcover.plugins.ik.problem import family_cap, farthest_subset

    assert family_cap(-1, 6) == 16 and family_cap(-1, 10) == 0 and family_cap(5, 10) == 5 and family_cap(0, 6) == 0
    kin = Kinematics(scene()[0]["robot"])
    rng = np.random.default_rng(3)
    X = rng.uniform(kin.lower, kin.upper, size=(40, kin.n))
    sel = farthest_subset(kin, X, 8)
    assert len(sel) == 8 and sel[0] == 0 and np.array_equal(sel, farthest_subset(kin, X, 8))

    def spread(idx):
        D = state_distance(kin, X[idx][:, None, :], X[idx][None, :, :])
        return D[~np.eye(len(idx), dtype=bool)].min()

    assert spread(sel) >= spread(np.arange(8))  # more spread than the first 8 in seed order
    assert np.array_equal(farthest_subset(kin, X, 50), np.arange(40))


def test_a_family_cap_bounds_every_cluster():
    base = result("batched_dls")
    capped = run_stage(BatchedDLSIK, {"m_sam": M_SAM, "max_families": 2}, scene()[0])["ik"]
    assert base.n_families.max() > 2 and capped.n_families.max() <= 2
    independent_check(scene()[0], capped)
