"""assembly/default: the C-space path from the LL tour, checked independently.

The cylinder scene is analytic, so "on the surface" is checked against the exact cylinder,
and validity with the Kinematics/CollisionChecker queries directly (not the stage's flags).
"""
from __future__ import annotations

import numpy as np
import pytest

from propcover.core.testing import StageContract
from propcover.plugins.assembly.default import AssemblyError, DefaultAssembly, concatenate, mark_visits
from propcover.plugins.collision.checker import CollisionChecker
from propcover.plugins.robot.kinematics import Kinematics


class TestAssemblyContract(StageContract):
    stage_cls = DefaultAssembly
    params = {}

    @pytest.fixture(autouse=True)
    def _inputs(self, scene, ll_solved):
        _, ll, tour = ll_solved
        self._in = {"tour": tour, "ll": ll, "ik": scene.ik, "samples": scene.samples, "robot": scene.robot,
                    "collision": scene.model}

    def make_inputs(self):
        return self._in


def test_path_is_valid_everywhere(assembled, scene):
    cp = assembled["path"]
    cp.check()
    kin = Kinematics(scene.robot)
    ck = CollisionChecker(scene.model, scene.robot, kinematics=kin)
    X = cp.xi
    assert kin.within_limits(X).all()
    assert (ck.d_O(X) > 0).all()
    assert (kin.clearance(X) >= scene.robot.d_safe_m).all()
    # every motion between consecutive configurations, sampled densely (1 mm of sphere travel)
    for a, b in zip(X[:-1], X[1:]):
        S = ck.motion_samples(a, b, step_m=0.001)
        assert kin.within_limits(S).all() and (ck.d_O(S) > 0).all()


def test_contact_segments_keep_the_tool_on_the_cylinder(assembled, scene):
    from synthetic import RADIUS

    cp = assembled["path"]
    kin = Kinematics(scene.robot)
    p0, n0 = kin.tool_pose(np.asarray(scene.robot.home, float))
    c = p0 + RADIUS * n0
    contact = cp.contact_mask()
    same = (cp.segment[:-1] == cp.segment[1:]) & contact[:-1]
    for i in np.flatnonzero(same):
        for t in (0.0, 1 / 3, 0.5, 2 / 3, 1.0):
            x = cp.xi[i] + t * (cp.xi[i + 1] - cp.xi[i])
            p, s = kin.tool_pose(x)
            r = p[:2] - c[:2]
            assert abs(np.linalg.norm(r) - RADIUS) <= 0.005 + 1e-9  # τ_p
            outward = np.r_[r / np.linalg.norm(r), 0.0]
            assert abs(s @ outward + 1.0) <= 0.2  # τ_o


def test_covers_every_point_with_components_minus_one_liftoffs(assembled, scene):
    cp = assembled["path"]
    kept = set(np.flatnonzero(scene.ik.labels >= 0).tolist())
    assert set(cp.point_ids[cp.point_ids >= 0].tolist()) == kept
    assert sum(k == "liftoff" for k in cp.segment_kind) == scene.ik.n_components - 1
    tp = assembled["tool_path"]
    assert tp.xyz.shape == (len(cp.xi), 3)


def test_concatenate_shares_joints_between_segments():
    a = np.zeros((2, 3))
    b = np.ones((3, 3))
    xi, seg, kinds, ids = concatenate([("contact", np.array([[0, 0, 0], [1, 1, 1.0]]), np.array([0, 1])),
                                       ("contact", np.array([[1, 1, 1.0], [2, 2, 2]]), np.array([1, 2])),
                                       ("liftoff", np.array([[2, 2, 2.0], [5, 5, 5], [3, 3, 3]]), np.array([2, -1, 3])),
                                       ("contact", np.array([[3, 3, 3.0], [4, 4, 4]]), np.array([3, 4]))])
    assert kinds == ["contact", "liftoff", "contact"]
    assert seg.tolist() == [0, 0, 0, 1, 1, 1, 2, 2]
    assert ids.tolist() == [0, 1, 2, 2, -1, 3, 3, 4]
    assert np.array_equal(xi[2], xi[3]) and np.array_equal(xi[5], xi[6])
    del a, b


def test_points_reached_only_by_liftoffs_become_contact_stops():
    """An isolated LL node (only H edges) at the tour's start and between two lift-offs: the path
    must not start with a lift-off nor pass the point inside one (it was neither covered nor a stop)."""
    pieces = [("liftoff", np.array([[0, 0, 0.0], [9, 9, 9], [1, 1, 1]]), np.array([0, -1, 1])),
              ("liftoff", np.array([[1, 1, 1.0], [8, 8, 8], [2, 2, 2]]), np.array([1, -1, 2])),
              ("contact", np.array([[2, 2, 2.0], [3, 3, 3]]), np.array([2, 3])),
              ("liftoff", np.array([[3, 3, 3.0], [7, 7, 7], [4, 4, 4]]), np.array([3, -1, 4]))]
    xi, seg, kinds, ids = concatenate(mark_visits(pieces))
    assert kinds == ["contact", "liftoff", "contact", "liftoff", "contact", "liftoff", "contact"]
    from propcover.plugins.assembly.artifacts import CSpacePath
    cp = CSpacePath(xi=xi, segment=seg, segment_kind=kinds, point_ids=ids, dof_names=["a", "b", "c"])
    cp.check()
    on = cp.contact_mask()
    assert sorted(set(ids[on & (ids >= 0)].tolist())) == [0, 1, 2, 3, 4]  # every point on a contact segment
    assert np.array_equal(xi[seg == 0], [[0, 0, 0]]) and np.array_equal(xi[seg == 6], [[4, 4, 4]])


def test_assembly_refuses_a_tour_of_another_graph(ll_solved, scene):
    from propcover.core.testing import run_stage
    from propcover.plugins.gtsp.artifacts import GTSPTour

    _, ll, tour = ll_solved
    bad = GTSPTour(nodes=tour.nodes[:-1], cost=0.0, backend="x", open_path=True)
    with pytest.raises(AssemblyError, match="LL tour"):
        run_stage(DefaultAssembly, {}, {"tour": bad, "ll": ll, "ik": scene.ik, "samples": scene.samples,
                                        "robot": scene.robot, "collision": scene.model})


def test_exports_and_rerun_logging(assembled, ll_solved, hl_solved, tmp_path):
    import rerun as rr

    from propcover.plugins.hl_graph.hierarchical import HierarchicalHL
    from propcover.plugins.ll_graph.hierarchical import HierarchicalLL

    hl_inst, hl, _ = hl_solved
    ll_inst, ll, _ = ll_solved
    files = DefaultAssembly().export(assembled, tmp_path)
    files += HierarchicalHL().export({"instance": hl_inst, "hl": hl}, tmp_path)
    files += HierarchicalLL().export({"instance": ll_inst, "ll": ll}, tmp_path)
    names = sorted(str(f.relative_to(tmp_path)) for f in files)
    assert names == ["gtsp/hl.gtsp", "gtsp/ll.gtsp", "path.csv", "plots/assembly_tool_path.png"]
    assert all(f.stat().st_size > 0 for f in files)
    import csv

    rows = list(csv.DictReader(open(tmp_path / "path.csv")))
    cp = assembled["path"]
    assert len(rows) == len(cp.xi) and [int(r["point_id"]) for r in rows] == cp.point_ids.tolist()
    assert {r["kind"] for r in rows} <= {"contact", "liftoff"}
    np.testing.assert_allclose([[float(r[n]) for n in cp.dof_names] for r in rows], cp.xi, rtol=1e-8, atol=1e-9)
    from propcover.plugins.gtsp.gtsplib import read_gtsp

    assert read_gtsp(tmp_path / "gtsp" / "ll.gtsp").n_nodes >= ll_inst.n_nodes
    rec = rr.RecordingStream("test", recording_id="t")
    rec.save(str(tmp_path / "run.rrd"))
    HierarchicalHL().log({"instance": hl_inst, "hl": hl}, rec, "hl_graph")
    HierarchicalLL().log({"instance": ll_inst, "ll": ll}, rec, "ll_graph")
    DefaultAssembly().log(assembled, rec, "path")
    rec.flush()
    assert (tmp_path / "run.rrd").stat().st_size > 0


def test_a_transit_edge_becomes_its_chain_of_surface_edges(ll_solved, scene):
    from propcover.plugins.assembly.default import AssemblyParams, tour_pieces
    from propcover.motion.classes import LINEAR, PIECEWISE, TRANSIT, transit_chain

    _, ll, _ = ll_solved
    u, v = (int(x) for x in np.argwhere(ll.edge_class == TRANSIT)[0])
    pieces, stats = tour_pieces(ll, np.array([u, v]), None, AssemblyParams(), scene.robot, scene.model)
    kind, Q, ids = pieces[0]
    chain = transit_chain(ll.t_pred, u, v)
    assert kind == "contact" and stats["edges_used"]["T"] == 1 and len(chain) >= 3
    assert np.array_equal(Q[0], ll.node_xi[u]) and np.array_equal(Q[-1], ll.node_xi[v])
    # it passes through every chain node's configuration, and each hop is a stored surface edge
    assert ids[ids >= 0].tolist() == ll.node_point[chain].tolist()
    assert all(ll.edge_class[a, b] in (LINEAR, PIECEWISE) for a, b in zip(chain[:-1], chain[1:]))
    assert all(any(np.array_equal(q, ll.node_xi[c]) for q in Q) for c in chain)


def test_liftoffs_are_refined_and_never_get_longer(assembled, ll_solved, scene):
    from propcover.core.testing import run_stage
    from propcover.motion.shorten import tool_travel

    _, ll, tour = ll_solved
    inputs = {"tour": tour, "ll": ll, "ik": scene.ik, "samples": scene.samples, "robot": scene.robot,
              "collision": scene.model}
    paper = run_stage(DefaultAssembly, {"liftoff_restarts": 0, "shorten": {"attempts": 0}}, inputs)
    assert "liftoff_refinement" not in paper["tool_path"].stats
    ref = assembled["tool_path"].stats["liftoff_refinement"]
    kin = Kinematics(scene.robot)

    def liftoffs(cp):
        return [cp.xi[cp.segment == k] for k, kind in enumerate(cp.segment_kind) if kind == "liftoff"]

    old, new = liftoffs(paper["path"]), liftoffs(assembled["path"])
    assert ref["paths"] == len(old) == len(new) == scene.ik.n_components - 1
    for a, b in zip(old, new):
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[-1], b[-1])
        assert tool_travel(kin, b) <= tool_travel(kin, a) * 1.02 + 1e-6
    assert ref["tool_travel_after_m"] <= ref["tool_travel_before_m"] + 1e-9
