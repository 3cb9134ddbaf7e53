"""The real pipeline (bseries_small scene → ik → hl → ll → path), checked independently. Slow."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.core.artifacts import content_digest
from propcover.core.testing import run_stage

pytestmark = pytest.mark.slow


def sharp_turns(xyz: np.ndarray, deg: float = 30.0) -> int:
    """Turns sharper than ``deg`` between consecutive non-zero tool displacements."""
    d = np.diff(xyz, axis=0)
    d = d[np.linalg.norm(d, axis=1) > 1e-6]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    cos = np.einsum("bi,bi->b", u[:-1], u[1:])
    return int((cos < np.cos(np.radians(deg))).sum())


def _run(u: dict, beta: float = 10.0) -> dict:
    from propcover.plugins.assembly.default import DefaultAssembly
    from propcover.plugins.gtsp import solve
    from propcover.plugins.hl_graph.hierarchical import HierarchicalHL
    from propcover.plugins.ll_graph.hierarchical import HierarchicalLL

    common = {k: u[k] for k in ("ik", "samples", "adjacency", "robot", "collision", "surfaces")}
    hl = run_stage(HierarchicalHL, {}, common)
    hl_tour = solve(hl["instance"], "lkh_noon_bean")
    ll = run_stage(HierarchicalLL, {"beta": beta}, dict(common, hl_tour=hl_tour, hl=hl["hl"]))
    ll_tour = solve(ll["instance"], "lkh_noon_bean")
    out = run_stage(DefaultAssembly, {}, {"tour": ll_tour, "ll": ll["ll"], "ik": u["ik"], "samples": u["samples"],
                                         "robot": u["robot"], "collision": u["collision"]})
    return {"hl": hl, "ll": ll, **out}


@pytest.fixture(scope="module")
def small():
    from upstream import upstream

    u = upstream("bseries_small")
    return u, _run(u)


def test_real_path_is_valid_and_on_the_blade(small):
    import open3d as o3d

    from propcover.plugins.collision.checker import CollisionChecker
    from propcover.plugins.robot.kinematics import Kinematics

    u, out = small
    cp = out["path"]
    kin = Kinematics(u["robot"])
    ck = CollisionChecker(u["collision"], u["robot"], kinematics=kin)
    X = cp.xi
    assert kin.within_limits(X).all() and (ck.d_O(X) > 0).all()
    assert (kin.clearance(X) >= u["robot"].d_safe_m).all()
    for a, b in zip(X[:-1], X[1:]):
        S = ck.motion_samples(a, b, step_m=u["collision"].motion_min_step_m)
        assert kin.within_limits(S).all() and (ck.d_O(S) > 0).all()
        assert (kin.clearance(S) >= u["robot"].d_safe_m).all()
    # contact motions: the tool stays on the blade mesh (τ_p plus the 5 mm chord sag allowance
    # of 5 cm steps on the curved blade) and faces it (τ_o) at interpolated points
    surf = u["surfaces"]
    scene = o3d.t.geometry.RaycastingScene()
    for v, f in zip(surf.vertices, surf.faces):
        scene.add_triangles(o3d.core.Tensor(np.asarray(v, np.float32)), o3d.core.Tensor(np.asarray(f, np.uint32)))
    contact = cp.contact_mask()
    same = np.flatnonzero((cp.segment[:-1] == cp.segment[1:]) & contact[:-1])
    T = np.array([1 / 3, 0.5, 2 / 3])
    Xi = (X[same, None] + T[None, :, None] * (X[same + 1] - X[same])[:, None]).reshape(-1, X.shape[1])
    p, s = kin.tool_pose(Xi)
    q = scene.compute_closest_points(o3d.core.Tensor(p.astype(np.float32)))
    dist = np.linalg.norm(q["points"].numpy() - p, axis=1)
    assert dist.max() <= 0.005 + 0.005
    n_face = q["primitive_normals"].numpy().astype(float)
    assert (np.abs(np.abs(np.einsum("bi,bi->b", s, n_face)) - 1.0) <= 0.2).all()


@pytest.mark.xfail(strict=False, reason="open: on bseries_small the IK families of neighbouring exemplars are "
                   "far apart in C-space (median ‖Δξ‖ ≈ 4.6), so few family pairs connect and the guide "
                   "needs extra lift-offs (6 for 1 component); see the issue 7 report")
def test_real_liftoffs_equal_components_minus_one(small):
    u, out = small
    n_lift = sum(1 for k in out["path"].segment_kind if k == "liftoff")
    assert out["tool_path"].stats["uncovered_points"] == []
    assert n_lift == u["ik"].n_components - 1


def test_isoline_term_reduces_sharp_turns(small):
    u, out10 = small
    out0 = _run(u, beta=0.0)
    t10 = sharp_turns(out10["tool_path"].xyz[out10["path"].contact_mask()])
    t0 = sharp_turns(out0["tool_path"].xyz[out0["path"].contact_mask()])
    assert t10 < t0, f"β = 10 gave {t10} sharp turns, β = 0 gave {t0}"


def test_one_and_two_workers_agree(scene):
    from graphs import HL_PARAMS, common

    from propcover.core.executors import ProcessExecutor
    from propcover.plugins.hl_graph.hierarchical import HierarchicalHL

    serial = run_stage(HierarchicalHL, HL_PARAMS, common(scene))
    ex = ProcessExecutor(2)
    try:
        par = run_stage(HierarchicalHL, HL_PARAMS, common(scene), executor=ex)
    finally:
        ex.close()
    assert {k: content_digest(v) for k, v in serial.items()} == {k: content_digest(v) for k, v in par.items()}
