"""ll_graph/hierarchical on the tiny cylinder scene: eq. (7) classes, Δφ, guide, stored paths."""
from __future__ import annotations

import numpy as np
import pytest

from graphs import LL_PARAMS, common
from propcover.core.testing import StageContract
from propcover.motion.classes import LIFTOFF, LINEAR, OTHER, PIECEWISE
from propcover.plugins.ll_graph.hierarchical import HierarchicalLL


class TestLLContract(StageContract):
    stage_cls = HierarchicalLL
    params = LL_PARAMS

    @pytest.fixture(autouse=True)
    def _inputs(self, scene, hl_solved):
        _, hl, tour = hl_solved
        self._in = dict(common(scene), hl_tour=tour, hl=hl)

    def make_inputs(self):
        return self._in


def test_one_node_per_point_in_guide_order(ll_solved, scene, hl_solved):
    inst, ll, _ = ll_solved
    kept = np.flatnonzero(scene.ik.labels >= 0)
    n = len(kept)
    assert sorted(ll.node_point[:n].tolist()) == kept.tolist()
    assert set(ll.node_point[n:].tolist()) <= set(kept.tolist())
    # the GTSP sets are the points; a point's set id is its first (guide) node
    assert np.array_equal(inst.set_of_node[:n], np.arange(n))
    assert np.array_equal(ll.node_point[inst.set_of_node], ll.node_point)
    # the first node of a point has the guide family of its cluster; every node its family's configuration
    fam = dict(zip(ll.guide_clusters.tolist(), ll.guide_families.tolist()))
    for u in range(len(ll.node_point)):
        if u < n:
            assert ll.node_family[u] == fam[int(ll.node_cluster[u])]
        else:  # an island continuation (family −1)
            assert ll.node_family[u] == -1
        row = np.flatnonzero((scene.ik.point == ll.node_point[u]) & (scene.ik.family == ll.node_family[u]))
        assert np.array_equal(scene.ik.configs[row[0]], ll.node_xi[u])


def test_classes_ordered_and_isoline_term(ll_solved, scene):
    inst, ll, _ = ll_solved
    W, K = inst.cost, ll.edge_class
    present = [k for k in (LINEAR, PIECEWISE, LIFTOFF, OTHER) if (K == k).any()]
    assert LINEAR in present and LIFTOFF in present
    for lo, hi in zip(present, present[1:]):
        assert len(ll.node_point) * W[K == lo].max() < W[K == hi].min()
    a, b = np.nonzero(K == LINEAR)
    phi = scene.samples.phi[ll.node_point]
    want = np.linalg.norm(ll.node_xi[a] - ll.node_xi[b], axis=1) + ll.beta * np.abs(phi[a] - phi[b])
    assert np.allclose(W[a, b], want)
    # E/F only between E_c neighbours, or between two of the guide's exemplars (exemplar_edges)
    E = {tuple(e) for e in scene.adjacency.edges.tolist()}
    exemplars = set(scene.ik.exemplars.tolist())
    a, b = np.nonzero((K == LINEAR) | (K == PIECEWISE))
    pa, pb = ll.node_point[a], ll.node_point[b]
    assert all((min(i, j), max(i, j)) in E or {int(i), int(j)} <= exemplars for i, j in zip(pa, pb))


def test_liftoff_candidates_only_between_guide_liftoff_clusters(ll_solved):
    _, ll, _ = ll_solved
    allowed = {frozenset((int(ll.guide_clusters[k]), int(ll.guide_clusters[k + 1]))) for k in ll.k_rrt}
    assert len(ll.g_pairs) > 0
    outside = 0  # candidates between surface pieces (piece_liftoff_pairs) need not follow the guide
    for (u, v), L in zip(ll.g_pairs, ll.g_length):
        outside += frozenset((int(ll.node_cluster[u]), int(ll.node_cluster[v]))) not in allowed
        q = ll.g_path_xi[ll.g_path_offsets[list(map(tuple, ll.g_pairs.tolist())).index((u, v))]:]
        assert np.allclose(q[0], ll.node_xi[u])
        assert L >= np.linalg.norm(ll.node_xi[u] - ll.node_xi[v]) - 1e-9
    assert outside <= ll.stats["piece_liftoff_pairs"]
    assert ll.stats["planner_calls"] <= len(ll.k_rrt) * 16 + ll.stats["piece_liftoff_pairs"]


def _table(n_points: int, edges: list[tuple[int, int]], clusters: list[int], families: list[int], kappa: list[int]):
    """A FamilyTable stub with the fields the island helpers read."""
    from types import SimpleNamespace

    members = [np.flatnonzero(np.array(clusters) == c) for c in range(max(clusters) + 1)]
    xi = [np.zeros((len(m), families[c], 2)) for c, m in enumerate(members)]
    return SimpleNamespace(point_edges=np.array(edges, dtype=np.int64).reshape(-1, 2),
                           cluster_of_point=np.array(clusters), members=members, xi=xi, kappa=np.array(kappa),
                           row_of=lambda: np.concatenate([np.arange(len(m)) for m in members]))


def _klass(M: int, surface: list[tuple[int, int]]) -> np.ndarray:
    K = np.full((M, M), OTHER, dtype=np.int8)
    for a, b in surface:
        K[a, b] = K[b, a] = LINEAR
    return K


def test_surface_cover_is_the_fewest_pieces_holding_every_point():
    from propcover.plugins.ll_graph.pieces import surface_cover as _surface_cover

    # points 0-1-2-3 on one component; guide nodes 0..3 join 0-1 and 2-3: two pieces, no island-free cover
    t = _table(4, [(0, 1), (1, 2), (2, 3)], [0, 0, 1, 1], [2, 2], [0, 0])
    node_point = np.array([0, 1, 2, 3])
    c, islands, _ = _surface_cover(_klass(4, [(0, 1), (2, 3)]), node_point, t)
    assert c == 2 and sorted(islands.tolist()) in ([0, 1], [2, 3])
    # another family's nodes at points 1 and 2 (nodes 4, 5) join both pieces into one piece holding all four
    node_point = np.array([0, 1, 2, 3, 1, 2])
    c, islands, main = _surface_cover(_klass(6, [(0, 1), (2, 3), (0, 4), (4, 5), (5, 3)]), node_point, t)
    assert c == 1 and len(islands) == 0 and main.all()
    # a piece that only repeats points of others does not lower the count: {0,1}, {2,3}, {1,2}
    c, _, _ = _surface_cover(_klass(6, [(0, 1), (2, 3), (4, 5)]), node_point, t)
    assert c == 2
    # two components: at least one piece each, islands are counted per component
    t2 = _table(4, [(0, 1), (2, 3)], [0, 0, 1, 1], [1, 1], [0, 1])
    c, islands, _ = _surface_cover(_klass(4, [(0, 1), (2, 3)]), np.arange(4), t2)
    assert c == 2 and len(islands) == 0


def test_continuation_seeds_pair_island_points_with_main_piece_neighbours():
    from propcover.plugins.ll_graph.pieces import continuation_seeds as _continuation_seeds

    E = np.array([(0, 1), (1, 2), (2, 3)])
    node_point = np.array([0, 1, 2, 3, 2])
    main = np.array([True, True, False, False, True])  # node 4 (point 2) is in the main piece
    pts, seeds = _continuation_seeds(E, np.array([2, 3]), node_point, main)
    assert sorted(zip(pts.tolist(), seeds.tolist())) == [(2, 1), (3, 4)]


def test_continuation_seeds_at_two_hops_skip_the_neighbours():
    from propcover.plugins.ll_graph.pieces import continuation_seeds as _continuation_seeds

    # a chain 0-1-2-3-4; island 4; main nodes at every point but 4
    E = np.array([(0, 1), (1, 2), (2, 3), (3, 4)])
    node_point = np.arange(5)
    main = np.array([True, True, True, True, False])
    assert _continuation_seeds(E, np.array([4]), node_point, main, hops=1)[1].tolist() == [3]
    assert _continuation_seeds(E, np.array([4]), node_point, main, hops=2)[1].tolist() == [2]
    assert _continuation_seeds(E, np.array([4]), node_point, main, hops=3)[1].tolist() == [1]
    # a triangle 0-1-2: point 0 is one hop from 2, so it is no 2-hop seed of 2
    E = np.array([(0, 1), (1, 2), (0, 2), (1, 3)])
    pts, seeds = _continuation_seeds(E, np.array([2]), np.arange(4), np.array([True, True, False, True]), hops=2)
    assert seeds.tolist() == [3]


def test_outward_seeds_pair_every_island_node_with_its_main_neighbour_points():
    from propcover.plugins.ll_graph.pieces import outward_seeds as _outward_seeds

    # chain 0-1-2-3; points 2 and 3 are islands; point 2 has two nodes (2, 4), point 3 one
    E = np.array([(0, 1), (1, 2), (2, 3)])
    node_point = np.array([0, 1, 2, 3, 2])
    main = np.array([True, True, False, False, False])
    pts, seeds = _outward_seeds(E, np.array([2, 3]), node_point, main)
    assert sorted(zip(pts.tolist(), seeds.tolist())) == [(1, 2), (1, 4)]  # point 3 has no main neighbour


def test_island_walks_go_outward_only_where_no_inward_walk_holds():
    from types import SimpleNamespace

    from propcover.plugins.ll_graph import continuation

    def walks(XA, PA, NA, PB, NB):  # a walk holds iff it goes toward smaller x
        ok = PA[:, 0] > PB[:, 0]
        return ok, [np.stack([a, a]) for a in XA], np.ones(len(XA))

    # chain 0-1-2-3 with main nodes at 0 and 3; island points 1 (reached from 0? no: 0 → 1 goes up)
    # and 2 (reached from 3 → 2, down); so only point 1 is walked out of, into point 0
    E = np.array([(0, 1), (1, 2), (2, 3)])
    node_point = np.arange(4)
    main = np.array([True, False, False, True])
    table = SimpleNamespace(points=np.c_[np.arange(4.0), np.zeros((4, 2))], normals=np.tile([0.0, 0, 1], (4, 1)))
    xi = np.eye(4)
    ip, seed, ok, _, _, inward = continuation.island_walks(walks, E, np.array([1, 2]), node_point, main, xi, table, 1,
                                                           outward=True)
    got = sorted(zip(ip.tolist(), seed.tolist(), ok.tolist(), inward.tolist()))
    assert got == [(0, 1, True, False), (1, 0, False, True), (2, 3, True, True)]
    ip, _, _, _, _, inward = continuation.island_walks(walks, E, np.array([1, 2]), node_point, main, xi, table, 1)
    assert inward.all() and sorted(ip.tolist()) == [1, 2]


def test_small_pieces_drop_points_that_only_a_touch_down_reaches():
    from propcover.plugins.ll_graph.pieces import small_pieces

    # one component; pieces {0, 1, 2}, {3} and {4}; point 4 also has node 5 in the first piece
    t = _table(5, [(0, 1), (1, 2), (2, 3), (3, 4)], [0, 0, 0, 0, 0], [1], [0])
    node_point = np.array([0, 1, 2, 3, 4, 4])
    K = _klass(6, [(0, 1), (1, 2), (2, 5)])
    assert small_pieces(K, node_point, 2, t).tolist() == [3]
    assert small_pieces(K, node_point, 1, t).tolist() == []
    assert small_pieces(K, node_point, 4, t).tolist() == [3]  # {0, 1, 2, 5} holds points 0, 1, 2 and 4
    assert small_pieces(K, node_point, 5, t).tolist() == [0, 1, 2, 3, 4]
    # a piece of two nodes at two island points is kept at min_points = 2
    node_point = np.array([0, 1, 2, 3, 4])
    assert small_pieces(_klass(5, [(0, 1), (1, 2), (3, 4)]), node_point, 2, t).tolist() == []


def test_small_pieces_count_only_the_points_no_main_piece_holds():
    from propcover.plugins.ll_graph.pieces import small_pieces

    # main piece {0, 1, 2} on points 0-1-2; island point 3 whose piece also reaches point 2
    # (node 4, as an outward walk that joined no main node leaves it): one point of its own
    t = _table(4, [(0, 1), (1, 2), (2, 3)], [0, 0, 0, 0], [1], [0])
    node_point = np.array([0, 1, 2, 3, 2])
    K = _klass(5, [(0, 1), (1, 2), (3, 4)])
    assert small_pieces(K, node_point, 2, t).tolist() == [3]
    # with a second island point 5 in that piece, it has two of its own and is kept
    t = _table(5, [(0, 1), (1, 2), (2, 3), (3, 4)], [0, 0, 0, 0, 0], [1], [0])
    node_point = np.array([0, 1, 2, 3, 2, 4])
    K = _klass(6, [(0, 1), (1, 2), (3, 4), (3, 5)])
    assert small_pieces(K, node_point, 2, t).tolist() == []


def test_components_are_recounted_on_the_points_left():
    from propcover.plugins.ll_graph.pieces import components_of

    # clusters 0-1-2 in a chain through points 1 and 3: dropping point 3 splits them
    t = _table(5, [(0, 1), (1, 2), (2, 3), (3, 4)], [0, 0, 1, 2, 2], [1, 1, 1], [0, 0, 0])
    t.points = np.zeros((5, 3))
    assert components_of(t, np.arange(5)) == 1
    assert components_of(t, np.array([0, 1, 2, 4])) == 2
    assert components_of(t, np.array([0, 1, 2])) == 1  # cluster 2 has no point left


def test_keep_nodes_renumbers_edges_and_f_paths():
    from propcover.plugins.ll_graph.build import _keep_nodes

    K = _klass(4, [(0, 1), (2, 3)])
    base = np.arange(16.0).reshape(4, 4)
    keep = np.array([True, False, True, True])
    (pts,), K2, b2, pairs, paths = _keep_nodes(keep, [np.array([10, 11, 12, 13])], K, base,
                                               [(0, 1), (2, 3)], [np.zeros((2, 1)), np.ones((2, 1))])
    assert pts.tolist() == [10, 12, 13] and K2[1, 2] == LINEAR and K2[0, 1] == OTHER
    assert b2[1, 2] == base[2, 3] and pairs == [(1, 2)] and paths[0][0, 0] == 1.0


def test_cover_nodes_leave_out_pieces_that_only_repeat_points():
    from propcover.plugins.ll_graph.pieces import cover_nodes

    # pieces {0,1}, {2,3} and, at the same points 1 and 2, {4,5}: the cover is the first two
    node_point = np.array([0, 1, 2, 3, 1, 2])
    assert cover_nodes(_klass(6, [(0, 1), (2, 3), (4, 5)]), node_point).tolist() == [True] * 4 + [False] * 2
    # when the third piece joins all four points, it alone is the cover
    K = _klass(6, [(0, 1), (2, 3), (0, 4), (4, 5), (5, 3)])
    assert cover_nodes(K, node_point).all()
    # one node per point: every piece is needed
    assert cover_nodes(_klass(4, [(0, 1)]), np.arange(4)).all()


def test_every_tour_node_lies_in_a_cover_piece(ll_solved):
    from propcover.plugins.ll_graph.pieces import cover_nodes

    _, ll, _ = ll_solved
    assert cover_nodes(ll.edge_class, ll.node_point).all()
    assert ll.stats["pruned_nodes"] >= 0


def test_piece_liftoff_pairs_join_every_two_cover_pieces_at_their_nearest_nodes():
    from propcover.plugins.ll_graph.pieces import piece_liftoff_pairs as _piece_liftoff_pairs

    # pieces {0, 1} and {2, 3}; nodes 1 and 2 are nearest in ξ
    node_point = np.arange(4)
    X = np.array([[0.0, 0], [1.0, 0], [1.5, 0], [5.0, 0]])
    pairs = _piece_liftoff_pairs(_klass(4, [(0, 1), (2, 3)]), node_point, X, np.ones(2), per_pair=1)
    assert pairs == [(1, 2)]
    assert len(_piece_liftoff_pairs(_klass(4, [(0, 1), (2, 3)]), node_point, X, np.ones(2), per_pair=3)) == 3
    assert _piece_liftoff_pairs(_klass(4, [(0, 1), (1, 2), (2, 3)]), node_point, X, np.ones(2), per_pair=2) == []


def test_instance_hints_for_the_windowed_tour(ll_solved):
    """set_group: each set's point's cluster; hub_nodes: the ends of the planned lift-offs (G)."""
    inst, ll, _ = ll_solved
    first = np.array([np.flatnonzero(inst.set_of_node == s)[0] for s in range(inst.n_sets)])
    assert np.array_equal(inst.set_group, ll.node_cluster[first])
    ends = np.unique(np.concatenate(np.nonzero(ll.edge_class == LIFTOFF)))
    assert len(ends) and np.array_equal(inst.hub_nodes, ends)
