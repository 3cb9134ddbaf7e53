"""Connected components of the point graph (E_c) and of the cluster graph G_C (paper III-B).

One place for the two graphs that count N_conn: the clusterer, the IK stage (after points
without IK are removed) and the LL stage (after its drop) all build G_C the same way.
"""
from __future__ import annotations

import numpy as np


def components(n: int, edges: np.ndarray) -> np.ndarray:
    """Component of each of ``n`` nodes joined by ``edges`` (E, 2), numbered by smallest member."""
    import networkx as nx  # imported where it runs (a warm run never does)

    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(map(tuple, np.asarray(edges, np.int64).reshape(-1, 2).tolist()))
    comp = np.empty(n, np.int64)
    for k, c in enumerate(sorted(nx.connected_components(g), key=min)):
        comp[list(c)] = k
    return comp


def cluster_graph(labels: np.ndarray, point_edges: np.ndarray, n_clusters: int) -> tuple[np.ndarray, np.ndarray]:
    """(E_C, κ) of G_C: the cluster pairs (a < b, unique, sorted) that a point edge joins,
    and the component of each of the ``n_clusters`` clusters (numbered by smallest cluster).
    ``labels``: cluster of each point, −1 for points left out (their edges are ignored)."""
    labels = np.asarray(labels, np.int64)
    e = np.asarray(point_edges, np.int64).reshape(-1, 2)
    e = e[(labels[e[:, 0]] >= 0) & (labels[e[:, 1]] >= 0)]
    ce = np.sort(labels[e], axis=1)
    ce = ce[ce[:, 0] != ce[:, 1]]
    ce = np.unique(ce, axis=0).reshape(-1, 2) if len(ce) else np.zeros((0, 2), np.int64)
    return ce.astype(np.int64), components(n_clusters, ce)


def n_components(labels: np.ndarray, point_edges: np.ndarray) -> int:
    """N_conn: components of G_C over the clusters that hold at least one point (label ≥ 0)."""
    labels = np.asarray(labels, np.int64)
    held = np.unique(labels[labels >= 0])
    if not len(held):
        return 0
    _, kappa = cluster_graph(labels, point_edges, int(held.max()) + 1)
    return int(len(np.unique(kappa[held])))
