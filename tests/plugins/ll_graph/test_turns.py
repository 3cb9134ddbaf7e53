"""Turn-aware LL-GTSP (ll_graph.turn_cost = headings): headings, expanded weights, tours, assembly."""
from __future__ import annotations

import numpy as np
import pytest

from graphs import LL_PARAMS, common
from propcover.motion.classes import LINEAR, NONE, OTHER, PIECEWISE, assemble_weights
from propcover.plugins.gtsp import solve
from propcover.plugins.gtsp.artifacts import GTSPInstance
from propcover.plugins.ll_graph.turns import expanded_weights, heading_vectors, plain_weights, turn_deviation
from propcover.plugins.verify.metrics import count_sharp_turns


def grid(rows: int, cols: int, h: float = 0.035):
    """Points of a rows × cols grid in the z = 0 plane, φ = y (rows are isolines), 4-neighbour edges."""
    y, x = np.mgrid[0:rows, 0:cols]
    P = np.stack([x.ravel() * h, y.ravel() * h, np.zeros(rows * cols)], axis=1)
    N = np.tile([0.0, 0.0, 1.0], (rows * cols, 1))
    idx = np.arange(rows * cols).reshape(rows, cols)
    E = np.concatenate([np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1),
                        np.stack([idx[:-1].ravel(), idx[1:].ravel()], 1)])
    return P, N, P[:, 1].copy(), E


def grid_graph(P: np.ndarray, E: np.ndarray, beta: float = 10.0, phi: np.ndarray | None = None):
    """E classes on the grid edges (cost = length + β|Δφ|), H elsewhere: one node per point."""
    M = len(P)
    klass = np.full((M, M), OTHER, dtype=np.int8)
    np.fill_diagonal(klass, NONE)
    base = np.zeros((M, M))
    phi = P[:, 1] if phi is None else phi
    for a, b in E:
        klass[a, b] = klass[b, a] = LINEAR
        base[a, b] = base[b, a] = np.linalg.norm(P[a] - P[b]) + beta * abs(phi[a] - phi[b])
    return klass, base


def test_headings_are_unit_tangents_starting_along_the_isoline():
    P, N, phi, E = grid(3, 4)
    H = heading_vectors(P, N, phi, E, 4)
    assert H.shape == (12, 4, 3)
    assert np.allclose(np.linalg.norm(H, axis=2), 1.0) and np.allclose(H[..., 2], 0.0)
    assert np.allclose(np.abs(H[:, 0, 0]), 1.0)  # k = 0: the isoline tangent (φ = y, rows along x)
    assert np.allclose(H[:, 1], [0.0, 1.0, 0.0])  # k = 1: the φ gradient
    flat = heading_vectors(P, N, np.zeros(12), E, 4)  # no gradient: still unit tangents
    assert np.allclose(np.linalg.norm(flat, axis=2), 1.0) and np.allclose(flat[..., 2], 0.0)


def test_deviation_is_free_up_to_its_angle_and_one_for_a_reversal():
    c = np.cos(np.radians([0.0, 10.0, 95.0, 180.0]))
    f = turn_deviation(c, 10.0)
    assert f[0] == 0.0 and f[1] == pytest.approx(0.0, abs=1e-9) and f[2] == pytest.approx(0.5) and f[3] == 1.0


def test_without_a_weight_every_copy_pair_has_the_plain_weights():
    P, N, phi, E = grid(3, 4)
    klass, base = grid_graph(P, E)
    klass[0, 1] = klass[1, 0] = PIECEWISE
    H = heading_vectors(P, N, phi, E, 4)
    W, B = assemble_weights(len(P), klass, base, 1e-3)
    Wx, Bx = expanded_weights(len(P), klass, base, P, H, 0.0, 10.0, 1e-3)
    assert np.array_equal(B, Bx) and Wx.shape == (48, 48)
    off = ~np.eye(len(P), dtype=bool)
    for k in range(4):
        for m in range(4):
            assert np.array_equal(Wx[k::4, m::4][off], W[off])
    assert np.array_equal(plain_weights(len(P), klass, base, 1e-3)[0], W)


def test_f_priced_with_e_drops_the_f_tier():
    P, N, phi, E = grid(2, 3)
    klass, base = grid_graph(P, E)
    klass[0, 1] = klass[1, 0] = PIECEWISE
    W, _ = plain_weights(len(P), klass, base, 1e-3, f_tier=False)
    assert W[0, 1] == base[0, 1]
    W_tier, B = plain_weights(len(P), klass, base, 1e-3)
    assert W_tier[0, 1] == B[0] + base[0, 1]


def tour_turns(nodes: np.ndarray, P: np.ndarray) -> int:
    return count_sharp_turns(P[nodes])


def test_turn_aware_tour_follows_the_rows():
    """On a 4 × 6 grid a boustrophedon takes 2 turns per row change (6 in all). Costs that only see
    edges leave the row-following open (a column step costs the same β·h wherever it is); the
    heading copies make the tour take the boustrophedon."""
    P, N, phi, E = grid(4, 6)
    klass, base = grid_graph(P, E, beta=10.0)
    H = heading_vectors(P, N, phi, E, 4)
    Wx, _ = expanded_weights(len(P), klass, base, P, H, 1.0, 10.0, 1e-3)
    inst = GTSPInstance(set_of_node=np.repeat(np.arange(len(P)), 4), cost=Wx, open_path=True, name="grid")
    nodes = np.asarray(solve(inst, "lkh_noon_bean").nodes) // 4
    assert sorted(nodes.tolist()) == list(range(len(P)))
    assert np.all(klass[nodes[:-1], nodes[1:]] == LINEAR)  # only grid edges: no lift-off
    assert tour_turns(nodes, P) == 6


@pytest.fixture(scope="module")
def turn_run(scene, hl_solved):
    from propcover.core.testing import run_stage
    from propcover.plugins.assembly.default import DefaultAssembly
    from propcover.plugins.ll_graph.hierarchical import HierarchicalLL

    _, hl, tour = hl_solved
    params = dict(LL_PARAMS, turn_cost="headings", turn_headings=4, f_tier=False)
    out = run_stage(HierarchicalLL, params, dict(common(scene), hl_tour=tour, hl=hl))
    ll_tour = solve(out["instance"], "lkh_noon_bean")
    path = run_stage(DefaultAssembly, {}, {"tour": ll_tour, "ll": out["ll"], "ik": scene.ik, "samples": scene.samples,
                                          "robot": scene.robot, "collision": scene.model})
    return out, ll_tour, path


def test_heading_copies_reach_the_instance_the_record_and_the_assembly(turn_run, ll_solved):
    out, ll_tour, path = turn_run
    inst, ll = out["instance"], out["ll"]
    M = len(ll.node_point)
    assert ll.heading_copies == 4 and inst.cost.shape == (4 * M, 4 * M)
    assert np.array_equal(inst.set_of_node[::4], inst.set_of_node[3::4])
    plain_inst, plain_ll, _ = ll_solved
    assert np.array_equal(ll.node_point, plain_ll.node_point)  # the same graph, only the instance differs
    # the windowed tour's hints: the same groups, and every heading copy of a lift-off end is a hub
    assert np.array_equal(inst.set_group, plain_inst.set_group)
    assert np.array_equal(inst.hub_nodes, (plain_inst.hub_nodes[:, None] * 4 + np.arange(4)).reshape(-1))
    nodes = np.asarray(ll_tour.nodes) // 4
    assert sorted(ll.node_point[nodes].tolist()) == sorted(np.unique(ll.node_point).tolist())
    cs = path["path"]
    covered = np.unique(cs.point_ids[cs.point_ids >= 0])
    assert np.array_equal(covered, np.unique(ll.node_point))
