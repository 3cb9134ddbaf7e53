"""Paper III-A on the real default scene: three B-series blades (scene/bseries_rudder)."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from scipy.spatial import cKDTree

from propcover.core.testing import run_stage
from propcover.plugins.clusterer.affinity_propagation import AffinityPropagationClusterer
from propcover.plugins.connectivity.ball_pivoting import BallPivoting
from propcover.plugins.sampler.isoline import IsolineSampler
from propcover.plugins.sampler.uniform import UniformSampler

generated = pytest.importorskip("propcover.plugins.scene.generated")
PAPER_H = 0.035  # gives the paper's point count (148 per blade in Test 1a) on our blade
_SURFACES = []


def surfaces():
    if not _SURFACES:
        _SURFACES.append(run_stage(generated.BSeriesRudderScene, {}, {})["surfaces"])
    return _SURFACES[0]


@pytest.mark.parametrize("h", [0.05, PAPER_H])
def test_bseries_isoline_uniform_bpa_clusters(h):
    S = surfaces()
    iso = run_stage(IsolineSampler, {"spacing_m": h}, {"surfaces": S})["samples"]
    uni = run_stage(UniformSampler, {"spacing_m": h}, {"surfaces": S})["samples"]
    per_iso = np.bincount(iso.surface_id, minlength=len(S.names))
    per_uni = np.bincount(uni.surface_id, minlength=len(S.names))
    assert np.all(np.abs(per_uni / per_iso - 1) <= 0.25), (per_iso, per_uni)
    if h == PAPER_H:
        assert np.all((per_iso >= 120) & (per_iso <= 180)), per_iso  # paper: 148 on one blade
    # separation on each side of the thin blade
    pairs = cKDTree(iso.points).query_pairs(0.5 * h, output_type="ndarray")
    assert not ((iso.normals[pairs[:, 0]] * iso.normals[pairs[:, 1]]).sum(1) > 0).any()
    for s in (iso, uni):
        a = run_stage(BallPivoting, {}, {"samples": s})["adjacency"]
        e = a.edges
        assert np.linalg.norm(s.points[e[:, 0]] - s.points[e[:, 1]], axis=1).max() <= 2 * h
        assert np.all(s.surface_id[e[:, 0]] == s.surface_id[e[:, 1]])
        g = nx.Graph()
        g.add_nodes_from(range(len(s)))
        g.add_edges_from(e.tolist())
        # rim edges dropped (max_normal_angle_deg): each blade's two faces are two pieces
        assert nx.number_connected_components(g) == 2 * len(S.names)
        c = run_stage(AffinityPropagationClusterer, {}, {"samples": s, "adjacency": a})["clusters"]
        assert c.n_components == 2 * len(S.names)
        assert len(S.names) * 3 <= len(c.exemplars) <= len(s) / 5
