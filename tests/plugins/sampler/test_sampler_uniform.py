"""Uniform (Poisson-disk) sampler: spacing, density against the isoline sampler, φ."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from propcover.core.testing import StageContract, run_stage
from propcover.plugins.sampler import synthetic
from propcover.plugins.sampler.isoline import IsolineSampler
from propcover.plugins.sampler.uniform import UniformSampler

H = 0.05


class TestUniformContract(StageContract):
    stage_cls = UniformSampler
    params = {"spacing_m": 0.1}

    def make_inputs(self):
        return {"surfaces": synthetic.surface_set({"rect": synthetic.rectangle(n=10),
                                                   "cyl": synthetic.cylinder_patch(n=12)})}


SURFACES = {
    "rectangle": lambda: synthetic.surface_set({"r": synthetic.rectangle()}),
    "cylinder": lambda: synthetic.surface_set({"c": synthetic.cylinder_patch()}),
    "twisted_strip": lambda: synthetic.surface_set({"t": synthetic.twisted_strip()}),
    "propeller": lambda: synthetic.synthetic_propeller(3),
}


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_density_matches_isoline_sampler(name):
    surfaces = SURFACES[name]()
    u = run_stage(UniformSampler, {"spacing_m": H}, {"surfaces": surfaces})["samples"]
    iso = run_stage(IsolineSampler, {"spacing_m": H}, {"surfaces": surfaces})["samples"]
    assert abs(len(u) / len(iso) - 1) <= 0.25, (len(u), len(iso))
    for sid in range(len(surfaces.names)):  # per surface too
        nu, ni = (u.surface_id == sid).sum(), (iso.surface_id == sid).sum()
        assert abs(nu / ni - 1) <= 0.25, (sid, nu, ni)


@pytest.mark.parametrize("name", ["rectangle", "cylinder", "twisted_strip"])
def test_nearest_neighbour_spacing_close_to_h(name):
    u = run_stage(UniformSampler, {"spacing_m": H}, {"surfaces": SURFACES[name]()})["samples"]
    d, _ = cKDTree(u.points).query(u.points, 2)
    nn = d[:, 1]
    assert nn.min() >= 0.83 * H * (1 - 1e-9)  # the Poisson-disk radius
    assert 0.8 * H <= nn.mean() <= 1.1 * H, nn.mean() / H


def test_phi_normals_and_ids():
    u = run_stage(UniformSampler, {"spacing_m": H}, {"surfaces": SURFACES["rectangle"]()})["samples"]
    assert np.all(u.isoline_id == -1)
    assert np.abs(u.phi - u.points[:, 0]).max() < 0.01  # φ = x on the rectangle
    assert np.allclose(u.normals, [0, 0, 1], atol=1e-9)
    assert u.surface_names == ["r"] and u.spacing_m == H


def test_seed_changes_points_but_not_density():
    s = SURFACES["rectangle"]()
    a = run_stage(UniformSampler, {"spacing_m": H, "seed": 0}, {"surfaces": s})["samples"]
    b = run_stage(UniformSampler, {"spacing_m": H, "seed": 1}, {"surfaces": s})["samples"]
    assert not np.array_equal(a.points, b.points)
    assert abs(len(a) - len(b)) <= 0.1 * len(a)
