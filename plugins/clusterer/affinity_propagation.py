"""Clusterer ``affinity_propagation``: exemplars by affinity propagation on eq. (1) (paper III-A c).

s_ij = −‖p_i − p_j‖ − w_s·arccos(n_i·n_j) for i ≠ j; s_ii = τ-th percentile of row i's
off-diagonal similarities (larger τ → more exemplars). scikit-learn's AffinityPropagation
with ``affinity="precomputed"`` and a fixed ``random_state``. Clusters that are not
connected in E_c are split into their connected pieces (see ``common.finish``).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.clusterer import common
from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.sampler.artifacts import Samples


@dataclass
class AffinityPropagationParams:
    w_s: float = param(0.1, ge=0.0, help="w_s of eq. (1): weight of the normal angle [m/rad]")
    tau: float = param(50.0, ge=0.0, le=100.0, help="τ: percentile of each row for the diagonal s_ii")
    scope: str = param("all", choices=("all", "surface"),
                       help="cluster all points together (paper) or each surface on its own (less memory)")
    damping: float = param(0.7, ge=0.5, lt=1.0, help="affinity-propagation damping factor")
    max_iter: int = param(1000, ge=1, help="maximum number of iterations")
    convergence_iter: int = param(30, ge=1, help="iterations with unchanged exemplars that stop it")
    random_state: int = param(0, ge=0, help="seed of sklearn's tie-breaking noise")


def affinity_propagation(points: np.ndarray, normals: np.ndarray, p: AffinityPropagationParams,
                         where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(labels, exemplar ids, S) by AP on eq. (1) over the given points."""
    from sklearn.cluster import AffinityPropagation  # 0.8 s to import: only where it runs
    from sklearn.exceptions import ConvergenceWarning

    n = len(points)
    S = common.similarity(points, normals, p.w_s)
    if n == 1:
        return np.zeros(1, np.int64), np.zeros(1, np.int64), S
    pref = common.preferences(S, p.tau)
    ap = AffinityPropagation(affinity="precomputed", preference=pref, damping=p.damping, max_iter=p.max_iter,
                             convergence_iter=p.convergence_iter, random_state=p.random_state)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ap.fit(S)
    failed = [w for w in caught if issubclass(w.category, ConvergenceWarning)]
    centers = np.asarray(ap.cluster_centers_indices_, dtype=np.int64)
    labels = np.asarray(ap.labels_, dtype=np.int64)
    if failed or len(centers) == 0 or (labels < 0).any():
        raise common.ClusteringError(
            f"{where}: affinity propagation did not converge on {n} points within max_iter = {p.max_iter} "
            f"(damping = {p.damping}, tau = {p.tau}); raise max_iter or damping (e.g. 0.9)")
    return labels, centers, S


@register
class AffinityPropagationClusterer(Stage):
    family = "clusterer"
    name = "affinity_propagation"
    version = "1"
    description = "affinity propagation on eq. (1), clusters split to be connected in E_c"
    Params = AffinityPropagationParams
    inputs = {"samples": Samples, "adjacency": Adjacency}
    outputs = {"clusters": Clusters}

    def run(self, inputs, ctx):
        s: Samples = inputs["samples"]
        adj: Adjacency = inputs["adjacency"]
        common.check_inputs(s, adj)
        p = self.params
        n = len(s)
        if p.scope == "all":
            groups = [np.arange(n)]
        else:
            groups = [g for g in (np.flatnonzero(s.surface_id == i) for i in range(len(s.surface_names))) if len(g)]
        raw = np.empty(n, np.int64)
        exemplars = []
        sim = common.BlockSimilarity(n)  # per surface: no N × N matrix
        offset = 0
        for g in groups:
            labels, centers, S = affinity_propagation(s.points[g], s.normals[g], p, "clusterer/affinity_propagation")
            raw[g] = labels + offset
            exemplars.append(g[centers])
            offset += len(centers)
            sim.add(g, S)
        clusters, n_split = common.finish(s, adj, raw, np.concatenate(exemplars), sim)
        ctx.note(f"affinity propagation: {offset} exemplars; {n_split} extra cluster(s) from splitting "
                 f"clusters not connected in E_c; {common.summary(clusters)}")
        return {"clusters": clusters}

    def log(self, outputs, rec, path):
        common.log_clusters(outputs["clusters"], rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        return common.plot_clusters(outputs["clusters"], folder, "clusters_affinity_propagation")
