"""f_lin (eq. 4), f_S (eq. 5), the batched motion check and the B constants."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.plugins.collision.checker import CollisionChecker
from propcover.motion.classes import LIFTOFF, LINEAR, NONE, OTHER, PIECEWISE, assemble_weights
from propcover.motion.connect import Connector, ConnectorSettings
from propcover.motion.cspace import lerp_fractions, slerp
from propcover.plugins.robot.kinematics import Kinematics


@pytest.fixture(scope="module")
def tools(scene):
    kin = Kinematics(scene.robot)
    ck = CollisionChecker(scene.model, scene.robot, kinematics=kin)
    return kin, ck


def _pairs(scene, fam_a=0, fam_b=0):
    """Neighbouring points of the first patch, family fam_a → fam_b."""
    ik, s = scene.ik, scene.samples
    E = scene.adjacency.edges
    E = E[(s.surface_id[E[:, 0]] == 0) & (s.surface_id[E[:, 1]] == 0)]

    def row(p, k):
        return int(np.flatnonzero((ik.point == p) & (ik.family == k))[0])

    ra = np.array([row(a, fam_a) for a in E[:, 0]])
    rb = np.array([row(b, fam_b) for b in E[:, 1]])
    return ik.configs[ra], ik.configs[rb], s.points[E[:, 0]], s.normals[E[:, 0]], s.points[E[:, 1]], s.normals[E[:, 1]]


def test_slerp_unit_and_endpoints():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(20, 3))
    b = rng.normal(size=(20, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    out = slerp(a, b, np.array([0.0, 0.5, 1.0]))
    assert np.allclose(np.linalg.norm(out, axis=-1), 1.0)
    assert np.allclose(out[:, 0], a) and np.allclose(out[:, 2], b)
    # the midpoint bisects the angle
    assert np.allclose(np.einsum("bi,bi->b", out[:, 1], a), np.einsum("bi,bi->b", out[:, 1], b))
    assert np.allclose(lerp_fractions(2), [1 / 3, 2 / 3])


def test_f_lin_neighbours_are_linear_and_checks_are_real(scene, tools):
    kin, ck = tools
    con = Connector(kin, ck, ConnectorSettings(ik_solver="projection"))
    XA, XB, PA, NA, PB, NB = _pairs(scene)
    ok = con.f_lin(XA, XB, PA, NA, PB, NB)
    assert ok.all()  # 5 cm apart on an exactly reachable cylinder
    # independent check of (4a)-(4d) at the interior fractions
    for t in lerp_fractions(2):
        X = XA + t * (XB - XA)
        p, s = kin.tool_pose(X)
        assert (np.linalg.norm(p - (PA + t * (PB - PA)), axis=1) <= 0.005).all()
        assert ck.valid(X).all()
    # a much tighter τ_p must refuse the pairs that turn about the cylinder axis (the lerp
    # leaves the surface there) and keep the purely vertical ones (an exact straight line)
    tight = Connector(kin, ck, ConnectorSettings(tau_p_m=1e-5, ik_solver="projection"))
    turns = np.linalg.norm((PA - PB)[:, :2], axis=1) > 1e-9
    assert np.array_equal(tight.f_lin(XA, XB, PA, NA, PB, NB), ~turns)
    # a wrong target normal must refuse them (4b)
    assert not con.f_lin(XA, XB, PA, -NA, PB, -NB).any()


def test_f_S_connects_what_f_lin_cannot(scene, tools):
    kin, ck = tools
    XA, XB, PA, NA, PB, NB = _pairs(scene)
    # far pairs: exemplar of the first cluster to points two cells away
    XB2, PB2, NB2 = np.roll(XB, 3, axis=0), np.roll(PB, 3, axis=0), np.roll(NB, 3, axis=0)
    s = ConnectorSettings(tau_p_m=0.002, ik_solver="projection")
    con = Connector(kin, ck, s)
    lin = con.f_lin(XA, XB2, PA, NA, PB2, NB2)
    r = con.f_S(XA, XB2, PA, NA, PB2, NB2)
    assert (~lin & r.ok).any(), "expected f_S to rescue some pairs f_lin refuses"
    for b in np.flatnonzero(r.ok):
        path = r.path[b]
        assert np.allclose(path[0], XA[b]) and np.allclose(path[-1], XB2[b])
        assert np.isclose(r.length[b], np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        # every piece is linearly connected and every state valid (independent)
        assert ck.valid(path).all()
        assert all(ck.motion_valid(path[k], path[k + 1]) for k in range(len(path) - 1))
        # the intermediate IK states sit on the interpolated targets
        t = lerp_fractions(s.n_lin)
        p, _ = kin.tool_pose(path[1:-1])
        assert np.linalg.norm(p - (PA[b] + t[:, None] * (PB2[b] - PA[b])), axis=1).max() <= s.tau_p_m
    assert np.isinf(r.length[~r.ok]).all()


def test_f_S_with_the_ik_family_solver(scene, tools):
    kin, ck = tools
    XA, XB, PA, NA, PB, NB = _pairs(scene, 0, 1)
    con = Connector(kin, ck, ConnectorSettings(ik_solver="dls"))
    r = con.f_S(XA[:4], XB[:4], PA[:4], NA[:4], PB[:4], NB[:4])
    assert r.ok.any()
    p, s = kin.tool_pose(r.path[r.ok][:, 1:-1].reshape(-1, kin.n))
    assert np.isfinite(p).all()


def test_motions_valid_equals_checker(scene, tools):
    kin, ck = tools
    rng = np.random.default_rng(3)
    X = scene.ik.configs
    a = X[rng.integers(0, len(X), 40)]
    b = X[rng.integers(0, len(X), 40)]
    b = b + rng.normal(0.0, 0.15, b.shape) * (rng.random((40, 1)) < 0.5)
    got = ck.motions_valid(a, b)
    want = np.array([ck.motion_valid(x, y) for x, y in zip(a, b)])
    assert np.array_equal(got, want)
    assert got.any() and not got.all()


@pytest.mark.parametrize("seed", range(5))
def test_b_constants_order_classes_for_all_weights(seed):
    rng = np.random.default_rng(seed)
    M = 30
    groups = np.repeat(np.arange(10), 3)
    klass = rng.integers(0, 4, (M, M)).astype(np.int8)
    klass[groups[:, None] == groups[None, :]] = NONE
    base = rng.random((M, M)) * rng.choice([0.01, 1.0, 50.0], size=(M, M))
    W, B = assemble_weights(10, klass, base, 1e-3)
    assert B[0] < B[1] < B[2]
    mx = {k: W[klass == k].max() for k in (LINEAR, PIECEWISE, LIFTOFF, OTHER) if (klass == k).any()}
    mn = {k: W[klass == k].min() for k in mx}
    ks = sorted(mx)
    for lo, hi in zip(ks, ks[1:]):
        assert mx[lo] < mn[hi]
        # a whole tour (10 edges) of the lower class costs less than one edge of the next
        assert 10 * mx[lo] < mn[hi]
    assert np.all(W[klass == OTHER] == B[2])


def test_surface_transit_chains_only_over_surface_edges():
    from propcover.motion.classes import TRANSIT, surface_transit, transit_chain

    # a path graph 0 - 1 - 2 - 3 of surface edges, and 4 reachable only by a lift-off
    M = 5
    klass = np.full((M, M), OTHER, dtype=np.int8)
    np.fill_diagonal(klass, NONE)
    base = np.zeros((M, M))
    for a, b, c, w in ((0, 1, LINEAR, 1.0), (1, 2, PIECEWISE, 2.0), (2, 3, LINEAR, 0.5)):
        klass[a, b] = klass[b, a] = c
        base[a, b] = base[b, a] = w
    klass[3, 4] = klass[4, 3] = LIFTOFF
    base[3, 4] = base[4, 3] = 9.0
    pred = surface_transit(klass, base)
    assert klass[0, 3] == TRANSIT and klass[3, 0] == TRANSIT and base[0, 3] == pytest.approx(3.5)
    assert klass[0, 2] == TRANSIT and base[0, 2] == pytest.approx(3.0)
    assert klass[0, 1] == LINEAR and klass[1, 2] == PIECEWISE  # surface edges unchanged
    assert klass[3, 4] == LIFTOFF and klass[0, 4] == OTHER  # no surface chain to 4
    assert transit_chain(pred, 0, 3) == [0, 1, 2, 3]
    assert transit_chain(pred, 3, 0) == [3, 2, 1, 0]
    with pytest.raises(ValueError):
        transit_chain(pred, 0, 4)
    # T ranks with the piecewise class: below every lift-off, above every linear edge
    W, B = assemble_weights(M, klass, base, 1e-3)
    t = klass == TRANSIT
    assert W[t].min() > W[klass == LINEAR].max() and W[t].max() < W[klass == LIFTOFF].min()
