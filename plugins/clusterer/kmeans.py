"""Clusterer ``kmeans`` (ablation): k-means on [p, w_n·n], same connectivity post-processing.

Features are the position [m] and the normal scaled by ``w_n`` [m], so w_n plays the role
of w_s in eq. (1). The exemplar of a cluster is its member nearest to the cluster centre
in feature space; clusters not connected in E_c are split as for affinity propagation.
"""
from __future__ import annotations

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
class KMeansParams:
    n_clusters: int = param(24, ge=1, help="k: number of k-means clusters before connectivity splitting")
    w_n: float = param(0.1, ge=0.0, help="weight of the unit normal in the feature vector [m]")
    n_init: int = param(10, ge=1, help="k-means restarts (best inertia kept)")
    random_state: int = param(0, ge=0, help="seed of the k-means++ initialisation")


@register
class KMeansClusterer(Stage):
    family = "clusterer"
    name = "kmeans"
    version = "1"
    description = "ablation: k-means on position + weighted normal, clusters split to be connected in E_c"
    Params = KMeansParams
    inputs = {"samples": Samples, "adjacency": Adjacency}
    outputs = {"clusters": Clusters}

    def run(self, inputs, ctx):
        s: Samples = inputs["samples"]
        adj: Adjacency = inputs["adjacency"]
        common.check_inputs(s, adj)
        p = self.params
        if p.n_clusters > len(s):
            raise common.ClusteringError(
                f"clusterer/kmeans: n_clusters = {p.n_clusters} exceeds the number of samples ({len(s)})")
        from sklearn.cluster import KMeans  # 0.8 s to import: only where it runs

        X = np.c_[s.points, p.w_n * s.normals]
        km = KMeans(n_clusters=p.n_clusters, n_init=p.n_init, random_state=p.random_state).fit(X)
        raw = np.asarray(km.labels_, np.int64)
        d = np.linalg.norm(X - km.cluster_centers_[raw], axis=1)
        exemplars = []
        for c in range(p.n_clusters):
            members = np.flatnonzero(raw == c)
            if len(members):
                exemplars.append(int(members[np.argmin(d[members])]))
        S = common.similarity(s.points, s.normals, p.w_n) if len(s) <= 4000 else None
        clusters, n_split = common.finish(s, adj, raw, np.asarray(exemplars, np.int64), S)
        ctx.note(f"k-means: k = {p.n_clusters}; {n_split} extra cluster(s) from splitting; {common.summary(clusters)}")
        return {"clusters": clusters}

    def log(self, outputs, rec, path):
        common.log_clusters(outputs["clusters"], rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        return common.plot_clusters(outputs["clusters"], folder, "clusters_kmeans")
