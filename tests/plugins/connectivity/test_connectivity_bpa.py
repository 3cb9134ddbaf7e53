"""Ball-pivoting connectivity E_c (paper III-A b)."""
from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from propcover.core.errors import ConfigError
from propcover.core.executors import SerialExecutor
from propcover.core.params import build_params
from propcover.core.progress import quiet
from propcover.core.stage import StageContext
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.connectivity.ball_pivoting import BallPivoting
from propcover.plugins.sampler import synthetic
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.sampler.isoline import IsolineSampler
from propcover.plugins.sampler.uniform import UniformSampler

H = 0.05


def samples(sampler, surfaces) -> Samples:
    return run_stage(sampler, {"spacing_m": H}, {"surfaces": surfaces})["samples"]


def stacked_plates():
    """Two parallel rectangles 0.3·h apart: a global BPA would join them."""
    V, F, r = synthetic.rectangle(0.5, 0.3, 10)
    V2 = V + [0.0, 0.0, 0.3 * H]
    return synthetic.surface_set({"lower": (V, F, r), "upper": (V2, F, r)})


class TestBallPivotingContract(StageContract):
    stage_cls = BallPivoting
    params = {}

    def make_inputs(self):
        return {"samples": samples(IsolineSampler, stacked_plates())}


def check(s: Samples, a: Adjacency) -> None:
    e = a.edges
    assert e.dtype == np.int64 and np.all(e[:, 0] < e[:, 1])
    assert len(np.unique(e, axis=0)) == len(e) and np.array_equal(e, np.unique(e, axis=0))
    length = np.linalg.norm(s.points[e[:, 0]] - s.points[e[:, 1]], axis=1)
    assert length.max() <= 2.0 * H
    assert np.all(s.surface_id[e[:, 0]] == s.surface_id[e[:, 1]])  # no cross-surface edge
    for sid in range(len(s.surface_names)):
        ids = np.flatnonzero(s.surface_id == sid)
        g = nx.Graph()
        g.add_nodes_from(ids.tolist())
        g.add_edges_from(e[np.isin(e[:, 0], ids)].tolist())
        assert nx.is_connected(g), (s.surface_names[sid], nx.number_connected_components(g))
    assert np.array_equal(a.isolated, np.setdiff1d(np.arange(len(s)), e.ravel()))


@pytest.mark.parametrize("sampler", [IsolineSampler, UniformSampler])
@pytest.mark.parametrize("scene", ["stacked_plates", "cylinder_and_strip", "propeller"])
def test_edges_short_per_surface_and_connected(sampler, scene):
    surfaces = {
        "stacked_plates": stacked_plates,
        "cylinder_and_strip": lambda: synthetic.surface_set({"c": synthetic.cylinder_patch(),
                                                             "t": synthetic.twisted_strip()}),
        "propeller": lambda: synthetic.synthetic_propeller(3),
    }[scene]()
    s = samples(sampler, surfaces)
    a = run_stage(BallPivoting, {"max_normal_angle_deg": 180.0}, {"samples": s})["adjacency"]  # the paper's E_c
    check(s, a)
    assert len(a.isolated) == 0
    # a triangulated sheet has about 3 edges per point
    assert 2.0 * len(s) <= len(a.edges) <= 3.2 * len(s)


@pytest.mark.parametrize("sampler", [IsolineSampler, UniformSampler])
def test_rim_edges_dropped_so_each_blade_face_is_its_own_piece(sampler):
    s = samples(sampler, synthetic.synthetic_propeller(3))
    a = run_stage(BallPivoting, {}, {"samples": s})["adjacency"]
    e = a.edges
    assert ((s.normals[e[:, 0]] * s.normals[e[:, 1]]).sum(axis=1) >= 0.5 - 1e-9).all()  # ≤ 60° everywhere
    for sid in range(len(s.surface_names)):
        ids = np.flatnonzero(s.surface_id == sid)
        g = nx.Graph()
        g.add_nodes_from(ids.tolist())
        g.add_edges_from(e[np.isin(e[:, 0], ids)].tolist())
        pieces = [np.array(sorted(c)) for c in nx.connected_components(g)]
        if sampler is IsolineSampler:  # samples on both faces: the two faces
            assert len(pieces) == 2, (s.surface_names[sid], [len(c) for c in pieces])
        for c in pieces:  # each piece on one side: all its normals within 90° of the piece's mean
            m = s.normals[c].mean(axis=0)
            assert (s.normals[c] @ m > 0).all()


def test_pure_bpa_on_a_plate_needs_no_bridges():
    s = samples(IsolineSampler, synthetic.surface_set({"r": synthetic.rectangle()}))
    a = run_stage(BallPivoting, {"bridge_components": False}, {"samples": s})["adjacency"]
    check(s, a)
    tri_edges = np.unique(np.sort(np.concatenate([a.triangles[:, [0, 1]], a.triangles[:, [1, 2]],
                                                  a.triangles[:, [0, 2]]]), axis=1), axis=0)
    assert np.array_equal(tri_edges, a.edges)  # E_c are exactly the BPA mesh edges


def test_isolated_point_is_reported():
    s = samples(IsolineSampler, synthetic.surface_set({"r": synthetic.rectangle(0.4, 0.2, 8)}))
    stray = Samples(points=np.r_[s.points, [[0.2, 0.1, 1.0]]], normals=np.r_[s.normals, [[0, 0, 1.0]]],
                    phi=np.r_[s.phi, 0.2], surface_id=np.r_[s.surface_id, 0], isoline_id=np.r_[s.isoline_id, 4],
                    spacing_m=s.spacing_m, surface_names=s.surface_names)
    ctx = StageContext(node="connectivity", executor=SerialExecutor(), progress=quiet())
    a = BallPivoting(build_params(BallPivoting.Params, {}, "t")).run({"samples": stray}, ctx)["adjacency"]
    assert a.isolated.tolist() == [len(s)]
    assert any("isolated" in m and str(len(s)) in m for m in ctx.messages)


def test_bad_radii_are_rejected():
    with pytest.raises(ConfigError, match="radius_factors"):
        build_params(BallPivoting.Params, {"radius_factors": [1.0, 0.5]}, "connectivity/ball_pivoting")
    with pytest.raises(ConfigError, match="radius_factors"):
        build_params(BallPivoting.Params, {"radius_factors": []}, "connectivity/ball_pivoting")


def test_log(tmp_path):
    import rerun as rr

    s = samples(IsolineSampler, stacked_plates())
    a = run_stage(BallPivoting, {}, {"samples": s})["adjacency"]
    rec = rr.RecordingStream("propcover-test")
    rec.save(str(tmp_path / "t.rrd"))
    BallPivoting().log({"adjacency": a}, rec, "connectivity")
    rec.flush()
    assert (tmp_path / "t.rrd").stat().st_size > 1000
