"""Isoline sampler and the heat-method geodesic helpers (paper III-A a)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from propcover.core.errors import ConfigError, InputError
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.sampler import geodesic, synthetic
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.sampler.isoline import IsolineSampler

H = 0.05

EXACT = {  # surface → (mesh, exact geodesic distance from its root)
    "rectangle": (synthetic.rectangle(), lambda V: V[:, 0]),
    "annulus": (synthetic.annular_sector(), lambda V: np.hypot(V[:, 0], V[:, 1]) - 0.1),
    "cylinder": (synthetic.cylinder_patch(), lambda V: 0.3 * np.arctan2(V[:, 1], V[:, 0])),
}


def isoline_samples(*names: str, **params) -> Samples:
    s = synthetic.surface_set({n: EXACT[n][0] if n in EXACT else getattr(synthetic, n)() for n in names})
    return run_stage(IsolineSampler, {"spacing_m": H, **params}, {"surfaces": s})["samples"]


class TestIsolineContract(StageContract):
    stage_cls = IsolineSampler
    params = {"spacing_m": 0.1}

    def make_inputs(self):
        return {"surfaces": synthetic.surface_set({"rect": synthetic.rectangle(n=10),
                                                   "cyl": synthetic.cylinder_patch(n=12)})}


@pytest.mark.parametrize("name", sorted(EXACT))
def test_heat_method_matches_exact_geodesic(name):
    (V, F, root), exact = EXACT[name]
    f = geodesic.surface_field(name, V, F, root, 0.25 * H)
    err = np.abs(f.phi - exact(f.vertices))
    assert err.max() < 0.02 * exact(f.vertices).max(), err.max()  # within 2 % of φ_max


@pytest.mark.parametrize("name", sorted(EXACT))
def test_points_lie_on_their_isoline(name):
    s = isoline_samples(name)
    exact = EXACT[name][1](s.points)
    # the discrete field is exactly j·h on its isoline; the true geodesic distance nearly so
    assert np.abs(s.phi - s.isoline_id * H).max() < 1e-5 * H
    (V, _, _), _ = EXACT[name]
    true_max = EXACT[name][1](V).max()
    assert np.abs(exact - s.isoline_id * H).max() < 0.02 * true_max  # the heat method's accuracy
    assert np.all(s.isoline_id >= 0)
    assert abs(s.isoline_id.max() - np.floor(true_max / H + 1e-6)) <= 1  # last isoline may be at φ_max


def pieces(s: Samples) -> list[np.ndarray]:
    """Runs of consecutive samples on one isoline piece (a jump > 1.6·h starts a new piece:
    an isoline can have several pieces, e.g. where φ_max ≈ j·h at a far edge)."""
    key = np.c_[s.surface_id, s.isoline_id]
    cut = np.flatnonzero((np.diff(key, axis=0) != 0).any(1)
                         | (np.linalg.norm(np.diff(s.points, axis=0), axis=1) > 1.6 * H)) + 1
    return np.split(np.arange(len(s)), cut)


@pytest.mark.parametrize("name", ["rectangle", "annulus", "cylinder", "twisted_strip"])
def test_spacing_along_isolines_and_separation(name):
    s = isoline_samples(name)
    runs = pieces(s)
    assert len(runs) <= np.unique(s.isoline_id).size + 2  # extra pieces are rare
    long_steps, short_steps = [], []
    for r in runs:
        step = np.linalg.norm(np.diff(s.points[r], axis=0), axis=1)
        (long_steps if len(step) >= 3 else short_steps).append(step)
    long_steps = np.concatenate(long_steps)
    assert len(long_steps) > 20
    # pieces of ≥ 3 segments: within ±20 % of h (round(L/h) equal segments)
    assert np.all(np.abs(long_steps / H - 1) <= 0.2), (long_steps.min() / H, long_steps.max() / H)
    # shorter pieces (L < 2.5·h) cannot always meet ±20 % with whole segments: [h/2, 1.6·h]
    for step in short_steps:
        assert np.all((step >= 0.5 * H) & (step <= 1.6 * H))
    d, _ = cKDTree(s.points).query(s.points, 2)
    assert d[:, 1].min() >= 0.5 * H


def test_normals_are_unit_and_outward():
    s = isoline_samples("rectangle", "cylinder")
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    rect, cyl = s.surface_id == 0, s.surface_id == 1
    assert np.allclose(s.normals[rect], [0, 0, 1], atol=1e-9)
    radial = s.points[cyl].copy()
    radial[:, 2] = 0
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert (s.normals[cyl] * radial).sum(1).min() > 0.99


def test_thin_two_sided_blade_keeps_both_faces_apart():
    s = run_stage(IsolineSampler, {"spacing_m": H}, {"surfaces": synthetic.synthetic_propeller(1)})["samples"]
    pairs = cKDTree(s.points).query_pairs(0.5 * H, output_type="ndarray")
    same_side = (s.normals[pairs[:, 0]] * s.normals[pairs[:, 1]]).sum(1) > 0
    assert not same_side.any()  # close pairs only across the thin blade (opposite faces)
    assert len(pairs) > 0


def test_isoline_spacing_param_controls_isoline_count():
    a = isoline_samples("rectangle")
    b = isoline_samples("rectangle", isoline_spacing_m=0.1)
    # j = 0 … ⌊φ_max/h⌋ with the discrete φ_max ≈ 1 m (the far edge may fall just short)
    assert np.unique(a.isoline_id).size in (20, 21) and np.unique(b.isoline_id).size in (10, 11)
    assert np.abs(b.points[:, 0] - 0.1 * b.isoline_id).max() < 0.01


def test_refinement_keeps_root_curve_and_bounds_edges():
    V, F, root = synthetic.rectangle(n=4)
    V2, F2, root2 = geodesic.refine(V, F, root, 0.07)
    assert geodesic.max_edge_length(V2, F2) <= 0.07
    assert np.allclose(V2[root2, 0], 0.0) and len(root2) == (V2[:, 0] == 0).sum()


def test_bad_inputs_are_reported():
    V, F, _ = synthetic.rectangle(n=4)
    s = synthetic.surface_set({"r": (V, F, np.zeros(0, np.int64))})
    with pytest.raises(InputError, match="root"):
        run_stage(IsolineSampler, {}, {"surfaces": s})
    with pytest.raises(ConfigError, match="spacing_m"):
        run_stage(IsolineSampler, {"spacing_m": -1.0}, {"surfaces": s})
    with pytest.raises(ConfigError, match="isoline_spacing_m"):
        run_stage(IsolineSampler, {"isoline_spacing_m": 0.0}, {"surfaces": s})


def test_log_and_export(tmp_path):
    import rerun as rr

    s = isoline_samples("rectangle")
    rec = rr.RecordingStream("propcover-test")
    rec.save(str(tmp_path / "t.rrd"))
    IsolineSampler().log({"samples": s}, rec, "samples")
    rec.flush()
    assert (tmp_path / "t.rrd").stat().st_size > 1000
    files = IsolineSampler().export({"samples": s}, tmp_path)
    assert files and files[0].suffix == ".png" and files[0].stat().st_size > 10_000
