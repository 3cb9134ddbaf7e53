"""hl_graph/hierarchical on the tiny cylinder scene: eq. (6) classes, constants, guide."""
from __future__ import annotations

import numpy as np
import pytest

from graphs import HL_PARAMS, common
from propcover.core.testing import StageContract
from propcover.motion.classes import LIFTOFF, LIFTOFFS, LINEAR, NONE, OTHER, PIECEWISE
from propcover.motion.cspace import a_norm
from propcover.plugins.gtsp.artifacts import check_tour
from propcover.plugins.hl_graph.hierarchical import HierarchicalHL


class TestHLContract(StageContract):
    stage_cls = HierarchicalHL
    params = HL_PARAMS

    @pytest.fixture(autouse=True)
    def _inputs(self, scene):
        self._in = common(scene)

    def make_inputs(self):
        return self._in


def test_classes_are_ordered_and_weights_match(hl_solved, scene):
    inst, hl, _ = hl_solved
    W, K = inst.cost, hl.edge_class
    assert np.array_equal(K, K.T)
    assert (K[hl.node_cluster[:, None] == hl.node_cluster[None, :]] == NONE).all()
    present = [k for k in (LINEAR, PIECEWISE, LIFTOFF, OTHER) if (K == k).any()]
    assert LINEAR in present and LIFTOFF in present and OTHER in present
    for lo, hi in zip(present, present[1:]):
        assert W[K == lo].max() < W[K == hi].min()
        assert hl.stats["n_clusters"] * W[K == lo].max() < W[K == hi].min()
    B1, B2, B3 = hl.B
    a, b = np.nonzero(K == LINEAR)
    assert np.allclose(W[a, b], a_norm(hl.node_xi[a] - hl.node_xi[b], np.ones(hl.node_xi.shape[1])))
    assert (W[K == OTHER] == B3).all()
    assert ((W[K == LIFTOFF] > B2) & (W[K == LIFTOFF] < B3)).all()


def test_case_conditions(hl_solved, scene):
    _, hl, _ = hl_solved
    K = hl.edge_class
    nc = hl.node_cluster
    EC = {tuple(e) for e in scene.ik.exemplar_edges.tolist()}
    a, b = np.nonzero((K == LINEAR) | (K == PIECEWISE))
    assert all((min(i, j), max(i, j)) in EC for i, j in zip(nc[a], nc[b]))  # A, B only between neighbours
    a, b = np.nonzero(K == LIFTOFF)
    for i, j in zip(nc[a], nc[b]):
        neighbours = (min(i, j), max(i, j)) in EC
        cross = hl.kappa[i] != hl.kappa[j] and np.linalg.norm(hl.exemplar_xyz[i] - hl.exemplar_xyz[j]) <= 1.0
        assert neighbours or cross
    # each planned cluster pair has one representative path ξ̄_i → ξ̄_j
    for r, ((i, j), ok) in enumerate(zip(hl.rrt_pairs, hl.rrt_ok)):
        if ok:
            path = hl.rrt_path_xi[hl.rrt_path_offsets[r]:hl.rrt_path_offsets[r + 1]]
            assert np.allclose(path[0], hl.xi_bar[i]) and np.allclose(path[-1], hl.xi_bar[j])
    # ξ̄ = argmin ‖ξ − mean‖ over the exemplar's families
    for c in range(len(hl.exemplar)):
        X = hl.node_xi[nc == c]
        assert np.allclose(hl.xi_bar[c], X[np.argmin(np.linalg.norm(X - X.mean(0), axis=1))])


def test_guide_has_components_minus_one_liftoffs(hl_solved):
    inst, hl, tour = hl_solved
    assert check_tour(inst, tour.nodes) == []
    cls = hl.edge_class[tour.nodes[:-1], tour.nodes[1:]]
    assert int(np.isin(cls, LIFTOFFS).sum()) == hl.stats["n_components"] - 1


def test_an_ik_without_clusters_is_refused_with_a_message(scene):
    """Issue #20: an IK result with every point removed made build_hl fail with IndexError."""
    from propcover.core.errors import InputError
    from propcover.core.testing import run_stage
    from propcover.plugins.ik.stages import assemble

    ik = scene.ik
    n = ik.configs.shape[1]
    empty = assemble([], len(ik.labels), np.zeros((0, 2), np.int64), n, ik.tau_p_m, ik.tau_o)
    with pytest.raises(InputError, match="the HL-GTSP would be empty: the IK result has no cluster"):
        run_stage(HierarchicalHL, HL_PARAMS, dict(common(scene), ik=empty))


def test_regions_hold_neighbouring_clusters_of_one_component():
    from propcover.plugins.hl_graph.build import regions

    rng = np.random.default_rng(0)
    xyz = np.concatenate([rng.uniform(0, 1, (30, 3)), rng.uniform(5, 6, (11, 3))])
    comp = np.repeat([0, 1], [30, 11])
    r = regions(xyz, comp, size=8)
    sizes = np.bincount(r)
    assert sizes.max() <= 8 and sizes.sum() == 41 and sizes.min() >= 2
    assert all(len(set(comp[r == g])) == 1 for g in np.unique(r))  # never across components
    # a region is compact: its spread is well below its component's
    spread = lambda P: np.ptp(P, axis=0).max()  # noqa: E731
    assert np.mean([spread(xyz[r == g]) for g in np.unique(r[comp == 0])]) < 0.8 * spread(xyz[comp == 0])
    assert np.array_equal(r, regions(xyz, comp, size=8))  # deterministic


def test_hl_instance_hints_for_a_windowed_guide(hl_solved):
    from propcover.plugins.gtsp.windowed import solve_windowed

    inst, hl, tour = hl_solved
    assert len(inst.set_group) == inst.n_sets
    ends = np.unique(np.concatenate(np.nonzero(hl.edge_class == LIFTOFF)))
    assert np.array_equal(inst.hub_nodes, ends)
    nodes, st = solve_windowed(inst, "lkh_noon_bean", {"runs": 1}, 3, 1, lambda f, items, d: [f(x) for x in items])
    assert check_tour(inst, nodes) == [] and len(st.windows) >= 2
