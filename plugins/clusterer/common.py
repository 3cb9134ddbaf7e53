"""Shared clustering steps: eq. (1) similarity, connectivity post-processing, E_C and κ.

Any raw clustering (affinity propagation, k-means) goes through :func:`finish`, which
splits clusters that are not connected in E_c into their connected pieces, picks each
piece's exemplar, orders clusters deterministically and builds the exemplar graph G_C.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from propcover.core.errors import PropcoverError
from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.connectivity.components import cluster_graph
from propcover.plugins.sampler.artifacts import Samples


class ClusteringError(PropcoverError):
    """Clustering could not produce clusters for these samples and params."""


def similarity(points: np.ndarray, normals: np.ndarray, w_s: float) -> np.ndarray:
    """Off-diagonal part of eq. (1): s_ij = −‖p_i − p_j‖ − w_s·arccos(n_i·n_j), diagonal 0."""
    d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    ang = np.arccos(np.clip(normals @ normals.T, -1.0, 1.0))
    S = -d - w_s * ang
    np.fill_diagonal(S, 0.0)
    return S


def preferences(S: np.ndarray, tau: float) -> np.ndarray:
    """Diagonal of eq. (1): the τ-th percentile of each row's off-diagonal similarities."""
    n = len(S)
    off = S[~np.eye(n, dtype=bool)].reshape(n, n - 1)
    return np.percentile(off, tau, axis=1)


def check_inputs(s: Samples, adj: Adjacency) -> None:
    n = len(s)
    if n == 0:
        raise ClusteringError("no sample points to cluster (the sampler produced 0 points)")
    if len(adj.edges) and (adj.edges.min() < 0 or adj.edges.max() >= n):
        raise ClusteringError(f"adjacency refers to point ids up to {int(adj.edges.max())} but there are "
                              f"only {n} samples: the adjacency was built for other samples")


class BlockSimilarity:
    """Eq. (1) similarities of groups of points (one surface each, ``scope: surface``) kept per
    group, not as one N × N matrix (23,235 points of a ship propeller: 4.3 GB): a cluster's
    members always lie in one group, and only their block is ever read."""

    def __init__(self, n: int) -> None:
        self.group = np.full(n, -1, np.int64)
        self.local = np.zeros(n, np.int64)
        self.blocks: list[np.ndarray] = []

    def add(self, ids: np.ndarray, S: np.ndarray) -> None:
        """The similarities ``S`` (len(ids) × len(ids)) among the points ``ids``."""
        self.group[ids] = len(self.blocks)
        self.local[ids] = np.arange(len(ids))
        self.blocks.append(S)

    def among(self, members: np.ndarray) -> np.ndarray:
        """S[members, members], the members all of one group."""
        g = np.unique(self.group[members])
        if len(g) != 1 or g[0] < 0:
            raise ValueError(f"points {members[:5].tolist()}… are not all of one similarity block")
        k = self.local[members]
        return self.blocks[int(g[0])][np.ix_(k, k)]


def _medoid(members: np.ndarray, S: "np.ndarray | BlockSimilarity | None", points: np.ndarray) -> int:
    """Member with the greatest total similarity to the others (Euclidean if S is None)."""
    if len(members) == 1:
        return int(members[0])
    if isinstance(S, BlockSimilarity):
        score = S.among(members).sum(1)
    elif S is not None:
        score = S[np.ix_(members, members)].sum(1)
    else:
        P = points[members]
        score = -np.linalg.norm(P[:, None] - P[None], axis=2).sum(1)
    return int(members[int(np.argmax(score))])


def finish(s: Samples, adj: Adjacency, raw_labels: np.ndarray, raw_exemplars: np.ndarray,
           S: "np.ndarray | BlockSimilarity | None") -> tuple[Clusters, int]:
    """Connected clusters, exemplars, E_C and κ from a raw labelling; returns (clusters, #splits).

    A raw cluster whose members are not connected by E_c edges among themselves becomes
    one cluster per connected piece. The piece holding the raw exemplar keeps it; any
    other piece takes its medoid under the similarity S (eq. (1)) as exemplar.
    """
    n = len(s)
    e = adj.edges
    same = raw_labels[e[:, 0]] == raw_labels[e[:, 1]] if len(e) else np.zeros(0, bool)
    ei = e[same]
    g = coo_matrix((np.ones(len(ei)), (ei[:, 0], ei[:, 1])), shape=(n, n)) if len(ei) else coo_matrix((n, n))
    n_pieces, piece = connected_components(g, directed=False)
    # order clusters by their smallest member id → labels independent of raw label numbering
    first = np.full(n_pieces, n, np.int64)
    np.minimum.at(first, piece, np.arange(n))
    rank = np.empty(n_pieces, np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(n_pieces)
    labels = rank[piece].astype(np.int64)
    n_c = n_pieces
    order = np.argsort(labels, kind="stable")
    groups = np.split(order, np.flatnonzero(np.diff(labels[order])) + 1)
    raw_ex = set(int(x) for x in raw_exemplars)
    exemplars = np.empty(n_c, np.int64)
    for c, members in enumerate(groups):
        held = [m for m in members.tolist() if m in raw_ex]
        exemplars[c] = held[0] if held else _medoid(members, S, s.points)
    n_raw = len(np.unique(raw_labels))
    ce, kappa = cluster_graph(labels, e, n_c)  # exemplar adjacency E_C and components κ of G_C
    clusters = Clusters(labels=labels, exemplars=exemplars, exemplar_edges=ce, kappa=kappa,
                        n_components=int(kappa.max() + 1) if n_c else 0,
                        points=np.asarray(s.points, np.float64))
    return clusters, n_c - n_raw


def summary(c: Clusters) -> str:
    sizes = np.bincount(c.labels)
    return (f"{len(c.exemplars)} clusters (sizes {sizes.min()}–{sizes.max()}, median {int(np.median(sizes))}), "
            f"{len(c.exemplar_edges)} exemplar edges, {c.n_components} component(s)")


def log_clusters(c: Clusters, rec: Any, path: str) -> None:
    """Points coloured by cluster, exemplars, and the exemplar graph G_C coloured by κ."""
    import rerun as rr

    from propcover.plugins.sampler.viz import label_colors

    if c.points is None or len(c.points) == 0:
        return
    rec.log(f"{path}/points", rr.Points3D(c.points, colors=label_colors(c.labels), radii=0.004))
    ex = c.points[c.exemplars]
    rec.log(f"{path}/exemplars", rr.Points3D(ex, colors=label_colors(np.arange(len(ex))), radii=0.010,
                                             labels=[str(i) for i in range(len(ex))]))
    if len(c.exemplar_edges):
        rec.log(f"{path}/exemplar_graph", rr.LineStrips3D(ex[c.exemplar_edges],
                                                          colors=label_colors(c.kappa[c.exemplar_edges[:, 0]]),
                                                          radii=0.002))


def plot_clusters(c: Clusters, folder: Path, stem: str) -> list[Path]:
    """plots/<stem>.png: points coloured by cluster, exemplars as stars, G_C as lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from propcover.plugins.sampler.viz import face_on_view, label_colors

    if c.points is None or len(c.points) == 0:
        return []
    P = c.points
    ex = P[c.exemplars]
    fig = plt.figure(figsize=(11, 5.2))
    for k, (elev, azim) in enumerate((face_on_view(P), (25.0, -60.0))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.scatter(P[:, 0], P[:, 1], P[:, 2], c=label_colors(c.labels) / 255.0, s=7, depthshade=False)
        for a, b in c.exemplar_edges:
            ax.plot(*np.c_[ex[a], ex[b]], color="k", lw=0.7)
        ax.scatter(ex[:, 0], ex[:, 1], ex[:, 2], c=label_colors(np.arange(len(ex))) / 255.0, s=60, marker="*",
                   edgecolors="k", linewidths=0.5, depthshade=False)
        for i, q in enumerate(ex):  # cluster ids, as hl.json / the rerun entities name them
            ax.text(q[0], q[1], q[2], f" {i}", fontsize=6)
        lo, hi = P.min(0), P.max(0)
        ctr, r = 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) or 1.0
        ax.set_xlim(ctr[0] - r, ctr[0] + r), ax.set_ylim(ctr[1] - r, ctr[1] + r), ax.set_zlim(ctr[2] - r, ctr[2] + r)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    fig.suptitle(f"{len(P)} points, {len(ex)} clusters (stars: exemplars, lines: E_C), "
                 f"{c.n_components} component(s); left: along the least-spread axis")
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.04, top=0.9, wspace=0.05)
    out = Path(folder) / "plots" / f"{stem}.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return [out]
