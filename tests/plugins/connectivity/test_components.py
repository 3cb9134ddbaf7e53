"""connectivity.components: point components, G_C's E_C and κ, N_conn on a subset of points."""
from __future__ import annotations

import networkx as nx
import numpy as np

from propcover.plugins.connectivity.components import cluster_graph, components, n_components


def test_components_are_numbered_by_smallest_member():
    comp = components(6, np.array([[4, 5], [1, 3], [3, 0]]))
    assert comp.tolist() == [0, 0, 1, 0, 2, 2]
    assert components(3, np.zeros((0, 2), np.int64)).tolist() == [0, 1, 2]


def test_cluster_graph_matches_networkx_on_random_graphs():
    rng = np.random.default_rng(0)
    for _ in range(50):
        n, c = 40, 9
        labels = rng.integers(-1, c, size=n)
        labels[:c] = np.arange(c)  # every cluster holds a point
        e = rng.integers(0, n, size=(rng.integers(0, 60), 2))
        ce, kappa = cluster_graph(labels, e, c)
        keep = (labels[e[:, 0]] >= 0) & (labels[e[:, 1]] >= 0) & (labels[e[:, 0]] != labels[e[:, 1]])
        want = {tuple(sorted(p)) for p in labels[e[keep]].tolist()}
        assert {tuple(p) for p in ce.tolist()} == want and (ce[:, 0] < ce[:, 1]).all()
        g = nx.Graph()
        g.add_nodes_from(range(c))
        g.add_edges_from(want)
        assert len(np.unique(kappa)) == nx.number_connected_components(g)
        for a, b in want:
            assert kappa[a] == kappa[b]
        assert kappa[0] == 0 and (np.diff(np.maximum.accumulate(kappa)) <= 1).all()  # smallest-first numbering


def test_n_components_counts_only_clusters_that_hold_points():
    # clusters 0-1-2 in a chain through points 0..3; dropping point 1 (the only 0–1 link) splits it
    labels = np.array([0, 1, 1, 2])
    e = np.array([[0, 1], [1, 2], [2, 3]])
    assert n_components(labels, e) == 1
    assert n_components(np.array([0, -1, 1, 2]), e) == 2
    # a cluster whose every point is dropped does not count
    assert n_components(np.array([-1, -1, -1, 2]), e) == 1
    assert n_components(np.full(4, -1), e) == 0
