"""ll_graph/hierarchical on the tiny cylinder scene: eq. (7) classes, Δφ, guide, stored paths."""
from __future__ import annotations

import numpy as np
import pytest

from graphs import LL_PARAMS, common
from propcover.core.testing import StageContract
from propcover.plugins.connector.classes import LIFTOFF, LINEAR, OTHER, PIECEWISE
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
    _, ll, _ = ll_solved
    kept = np.flatnonzero(scene.ik.labels >= 0)
    assert sorted(ll.node_point.tolist()) == kept.tolist()
    # node k has the guide family of its cluster, and that family's configuration
    fam = dict(zip(ll.guide_clusters.tolist(), ll.guide_families.tolist()))
    for u in range(len(ll.node_point)):
        assert ll.node_family[u] == fam[int(ll.node_cluster[u])]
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
    for (u, v), L in zip(ll.g_pairs, ll.g_length):
        assert frozenset((int(ll.node_cluster[u]), int(ll.node_cluster[v]))) in allowed
        q = ll.g_path_xi[ll.g_path_offsets[list(map(tuple, ll.g_pairs.tolist())).index((u, v))]:]
        assert np.allclose(q[0], ll.node_xi[u])
        assert L >= np.linalg.norm(ll.node_xi[u] - ll.node_xi[v]) - 1e-9
    assert ll.stats["planner_calls"] <= len(ll.k_rrt) * 16
