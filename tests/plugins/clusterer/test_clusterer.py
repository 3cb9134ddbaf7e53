"""Clusterers: affinity propagation on eq. (1) and the k-means ablation (paper III-A c)."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from propcover.core.testing import StageContract, run_stage
from propcover.plugins.clusterer import common
from propcover.plugins.clusterer.affinity_propagation import AffinityPropagationClusterer
from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.clusterer.kmeans import KMeansClusterer
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.connectivity.ball_pivoting import BallPivoting
from propcover.plugins.sampler import synthetic
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.sampler.isoline import IsolineSampler
from propcover.plugins.sampler.uniform import UniformSampler

H = 0.05
_CACHE: dict[str, tuple[Samples, Adjacency]] = {}


def scene(name: str) -> tuple[Samples, Adjacency]:
    """Samples + E_c of a synthetic scene (computed once per test session)."""
    if name not in _CACHE:
        surfaces = {
            "propeller": lambda: synthetic.synthetic_propeller(3),
            "two_sheets": lambda: synthetic.surface_set({"c": synthetic.cylinder_patch(),
                                                         "t": synthetic.twisted_strip()}),
        }[name]()
        sampler = UniformSampler if name == "two_sheets" else IsolineSampler
        s = run_stage(sampler, {"spacing_m": H}, {"surfaces": surfaces})["samples"]
        _CACHE[name] = (s, run_stage(BallPivoting, {}, {"samples": s})["adjacency"])
    return _CACHE[name]


class TestAffinityPropagationContract(StageContract):
    stage_cls = AffinityPropagationClusterer
    params = {"tau": 50.0}

    def make_inputs(self):
        s, a = scene("two_sheets")
        return {"samples": s, "adjacency": a}


class TestKMeansContract(StageContract):
    stage_cls = KMeansClusterer
    params = {"n_clusters": 8}

    def make_inputs(self):
        s, a = scene("two_sheets")
        return {"samples": s, "adjacency": a}


def check(s: Samples, a: Adjacency, c: Clusters) -> None:
    n_c = len(c.exemplars)
    assert c.labels.shape == (len(s),) and set(np.unique(c.labels)) == set(range(n_c))
    assert np.array_equal(c.labels[c.exemplars], np.arange(n_c))  # each exemplar is in its cluster
    e = a.edges
    for k in range(n_c):  # every cluster connected in E_c
        members = np.flatnonzero(c.labels == k)
        g = nx.Graph()
        g.add_nodes_from(members.tolist())
        g.add_edges_from(e[(c.labels[e[:, 0]] == k) & (c.labels[e[:, 1]] == k)].tolist())
        assert nx.is_connected(g), k
    expect = np.unique(np.sort(c.labels[e], axis=1), axis=0)
    expect = expect[expect[:, 0] != expect[:, 1]]
    assert np.array_equal(c.exemplar_edges, expect)  # E_C from E_c
    assert np.all(c.kappa[c.exemplar_edges[:, 0]] == c.kappa[c.exemplar_edges[:, 1]])
    assert c.n_components == len(np.unique(c.kappa))
    # before IK the components are the pieces of E_c (the surfaces, each blade face once rim edges are dropped)
    g = nx.Graph()
    g.add_nodes_from(range(len(s)))
    g.add_edges_from(e.tolist())
    assert c.n_components == nx.number_connected_components(g) >= len(s.surface_names)
    for k in range(c.n_components):
        assert len(np.unique(s.surface_id[np.isin(c.labels, np.flatnonzero(c.kappa == k))])) == 1


@pytest.mark.parametrize("name", ["propeller", "two_sheets"])
@pytest.mark.parametrize("stage,params", [(AffinityPropagationClusterer, {}),
                                          (AffinityPropagationClusterer, {"scope": "surface", "tau": 10.0}),
                                          (KMeansClusterer, {"n_clusters": 12})])
def test_clusters_connected_and_components_are_surfaces(name, stage, params):
    s, a = scene(name)
    c = run_stage(stage, params, {"samples": s, "adjacency": a})["clusters"]
    check(s, a, c)
    again = run_stage(stage, params, {"samples": s, "adjacency": a})["clusters"]
    assert np.array_equal(c.labels, again.labels) and np.array_equal(c.exemplars, again.exemplars)
    assert 1 < len(c.exemplars) < len(s) / 3


def test_tau_controls_the_number_of_exemplars():
    s, a = scene("propeller")
    counts = [len(run_stage(AffinityPropagationClusterer, {"tau": t}, {"samples": s, "adjacency": a})
                  ["clusters"].exemplars) for t in (5.0, 50.0, 90.0)]
    assert counts[0] <= counts[1] < counts[2], counts


def test_eq1_similarity_and_percentile_diagonal():
    P = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0.0]])
    N = np.array([[0, 0, 1], [0, 0, 1], [0, 1, 0.0]])
    S = common.similarity(P, N, w_s=0.5)
    assert S[0, 1] == pytest.approx(-1.0) and S[0, 2] == pytest.approx(-2 - 0.5 * np.pi / 2)
    assert np.allclose(S, S.T)
    pref = common.preferences(S, 50.0)
    assert pref[0] == pytest.approx(np.median([S[0, 1], S[0, 2]]))


def test_disconnected_cluster_is_split_with_medoid_exemplar():
    # a line of 7 points, edges 0-1-2 and 4-5-6 (3 isolated); raw cluster {0,1,2,5,6} + {3,4}
    P = np.c_[np.arange(7.0), np.zeros(7), np.zeros(7)]
    s = Samples(points=P, normals=np.tile([0, 0, 1.0], (7, 1)), phi=P[:, 0], surface_id=np.zeros(7, np.int64),
                isoline_id=np.zeros(7, np.int64), spacing_m=1.0, surface_names=["line"])
    a = Adjacency(edges=np.array([[0, 1], [1, 2], [4, 5], [5, 6]]), isolated=np.array([3]))
    raw = np.array([0, 0, 0, 1, 1, 0, 0])
    c, n_split = common.finish(s, a, raw, np.array([1, 4]), common.similarity(P, s.normals, 0.0))
    assert n_split == 2
    assert c.labels.tolist() == [0, 0, 0, 1, 2, 3, 3]
    assert c.exemplars.tolist() == [1, 3, 4, 5]  # raw exemplars kept; {3}: itself; {5, 6}: medoid (tie → first)
    assert c.exemplar_edges.tolist() == [[2, 3]]
    assert c.kappa.tolist() == [0, 1, 2, 2] and c.n_components == 3


def test_non_convergence_is_a_clear_error():
    s, a = scene("two_sheets")
    with pytest.raises(common.ClusteringError, match="did not converge.*max_iter"):
        run_stage(AffinityPropagationClusterer, {"max_iter": 2, "convergence_iter": 1, "damping": 0.99},
                  {"samples": s, "adjacency": a})


def test_kmeans_k_larger_than_points_is_rejected():
    s, a = scene("two_sheets")
    with pytest.raises(common.ClusteringError, match="n_clusters"):
        run_stage(KMeansClusterer, {"n_clusters": len(s) + 1}, {"samples": s, "adjacency": a})


def test_log_and_export(tmp_path):
    import rerun as rr

    s, a = scene("propeller")
    c = run_stage(AffinityPropagationClusterer, {}, {"samples": s, "adjacency": a})["clusters"]
    rec = rr.RecordingStream("propcover-test")
    rec.save(str(tmp_path / "t.rrd"))
    AffinityPropagationClusterer().log({"clusters": c}, rec, "clusters")
    rec.flush()
    assert (tmp_path / "t.rrd").stat().st_size > 1000
    files = AffinityPropagationClusterer().export({"clusters": c}, tmp_path)
    assert files and files[0].stat().st_size > 10_000


def test_block_similarity_gives_the_dense_matrix_medoids():
    """scope: surface keeps eq. (1) per surface (BlockSimilarity) instead of an N × N matrix with
    −inf between surfaces: every medoid of a split cluster is the one the dense matrix gives."""
    s, _ = scene("two_sheets")
    n = len(s)
    dense = np.full((n, n), -np.inf)
    blocks = common.BlockSimilarity(n)
    for i in range(len(s.surface_names)):
        g = np.flatnonzero(s.surface_id == i)
        S = common.similarity(s.points[g], s.normals[g], 0.1)
        dense[np.ix_(g, g)] = S
        blocks.add(g, S)
    rng = np.random.default_rng(2)
    for _ in range(30):
        g = np.flatnonzero(s.surface_id == rng.integers(len(s.surface_names)))
        members = np.sort(rng.choice(g, size=min(len(g), int(rng.integers(2, 12))), replace=False))
        assert common._medoid(members, blocks, s.points) == common._medoid(members, dense, s.points)
        assert np.array_equal(blocks.among(members), dense[np.ix_(members, members)])
    two = np.array([np.flatnonzero(s.surface_id == 0)[0], np.flatnonzero(s.surface_id == 1)[0]])
    with pytest.raises(ValueError, match="one similarity block"):
        blocks.among(two)
