"""Both backends against brute force on small asymmetric instances; tour validity; open paths."""
from __future__ import annotations

import numpy as np
import pytest
from gtsp_cases import brute_force, random_instance

from propcover.core.errors import ConfigError, InputError
from propcover.plugins.gtsp import GTSPInstance, check_tour, solve, solve_with_stats, tour_cost

BACKENDS = ["lkh_noon_bean", "glns"]
CASES = [(seed, m) for seed, m in zip(range(10), [5, 6, 7, 8, 6, 7, 5, 8, 7, 6])]


def _bf(inst):
    return brute_force(inst)[0]


@pytest.fixture(scope="module")
def cases():
    out = []
    for seed, m in CASES:
        inst = random_instance(seed, m, max_size=2 if m == 8 else 3)  # 8 sets: 5040 orders × 2^8
        out.append((inst, _bf(inst)))
    return out


@pytest.mark.parametrize("backend", BACKENDS)
def test_backends_find_brute_force_optimum(cases, backend):
    for inst, best in cases:
        tour = solve(inst, backend, seed=1)
        assert check_tour(inst, tour.nodes) == []
        assert tour.cost == pytest.approx(tour_cost(inst, tour.nodes), rel=1e-12)
        assert tour.cost == pytest.approx(best, rel=1e-9), (inst.name, inst.n_sets, backend)
        assert tour.backend == backend


@pytest.mark.parametrize("backend", BACKENDS)
def test_open_path_optimum(backend):
    for seed, m in [(20, 5), (21, 6), (22, 7)]:
        inst = random_instance(seed, m, open_path=True)
        best = _bf(inst)
        closed = GTSPInstance(inst.set_of_node, inst.cost, open_path=False)
        tour = solve(inst, backend, seed=2)
        assert tour.open_path
        assert check_tour(inst, tour.nodes) == []
        # path cost: no closing edge
        n = tour.nodes
        assert tour.cost == pytest.approx(float(inst.cost[n[:-1], n[1:]].sum()), rel=1e-12)
        assert tour.cost == pytest.approx(best, rel=1e-9)
        assert best < _bf(closed)  # the path really is a different problem here


@pytest.mark.parametrize("backend", BACKENDS)
def test_forbidden_edges_avoided(backend):
    for seed in (30, 31, 32):
        inst = random_instance(seed, 6, forbid=0.35)
        best = _bf(inst)
        assert np.isfinite(best)
        tour = solve(inst, backend, seed=1)
        assert check_tour(inst, tour.nodes) == []
        assert tour.cost == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_instance_is_refused(backend):
    inst = random_instance(40, 5)
    C = inst.cost.copy()
    target = inst.set_of_node == 2
    C[:, target] = np.inf  # nothing may enter set 2
    bad = GTSPInstance(inst.set_of_node, C)
    with pytest.raises(InputError, match="forbidden"):
        solve(bad, backend)


def test_tiny_instances():
    for m in (1, 2, 3):
        inst = random_instance(50 + m, m)
        best = _bf(inst)
        for b in BACKENDS:
            t = solve(inst, b)
            assert check_tour(inst, t.nodes) == []
            assert t.cost == pytest.approx(best, rel=1e-9)


def test_check_tour_catches_bad_tours():
    inst = random_instance(60, 4, max_size=2)
    sets = inst.sets()
    good = np.array([s[0] for s in sets])
    assert check_tour(inst, good) == []
    assert any("4 sets" in p for p in check_tour(inst, good[:3]))
    two = good.copy()
    two[1] = sets[0][-1] if len(sets[0]) > 1 else sets[2][0]
    assert any("more than once" in p for p in check_tour(inst, two))
    assert check_tour(inst, np.array([0, 1, 2, 99])) != []
    C = inst.cost.copy()
    C[good[0], good[1]] = np.inf
    assert any("forbidden" in p for p in check_tour(GTSPInstance(inst.set_of_node, C), good))


def test_glns_deterministic_for_a_seed():
    inst = random_instance(70, 12, max_size=4)
    a = solve(inst, "glns", seed=5, max_iterations=400)
    b = solve(inst, "glns", seed=5, max_iterations=400)
    assert np.array_equal(a.nodes, b.nodes)


def test_solve_with_stats_and_option_errors():
    inst = random_instance(80, 6)
    res = solve_with_stats(inst, "lkh_noon_bean", runs=2, seed=3)
    assert res.seconds > 0 and res.stats["atsp_nodes"] == inst.n_nodes
    assert res.stats["contiguous"]
    with pytest.raises(ConfigError, match="unknown GTSP backend"):
        solve(inst, "glkh")
    with pytest.raises(ConfigError, match="max_trails"):
        solve(inst, "lkh_noon_bean", max_trails=3)


def test_from_edges_and_instance_validation():
    son = np.array([0, 0, 1, 2])
    inst = GTSPInstance.from_edges(son, [0, 2, 3, 1], [2, 3, 0, 3], [1.0, 2.0, 3.0, 5.0])
    assert inst.cost[0, 2] == 1.0 and np.isinf(inst.cost[2, 0])
    t = solve(inst, "glns")
    assert t.cost == pytest.approx(6.0)
    assert t.nodes.tolist() in ([0, 2, 3], [2, 3, 0], [3, 0, 2])
    with pytest.raises(InputError, match="two sets"):
        GTSPInstance.from_sets([[0, 1], [1, 2]], np.zeros((3, 3)))
    with pytest.raises(InputError, match="no set"):
        GTSPInstance.from_sets([[0], [2]], np.zeros((3, 3)))
    with pytest.raises(InputError, match="NaN"):
        GTSPInstance(np.array([0, 1]), np.array([[0, np.nan], [1, 0]]))
    with pytest.raises(InputError, match="set ids"):
        GTSPInstance(np.array([0, 2]), np.zeros((2, 2)))


def test_atsp_image_is_the_noon_bean_tour_of_the_gtsp_tour():
    from propcover.plugins.gtsp.common import closed_form
    from propcover.plugins.gtsp.glns import construct
    from propcover.plugins.gtsp.noon_bean import atsp_image, cycle_successor, read_back

    cf = closed_form(random_instance(41, 12, max_size=4))
    ub = np.asarray(construct(cf, seed=1), dtype=np.int64)
    img = atsp_image(cycle_successor(cf), ub)
    assert np.array_equal(np.sort(img), np.arange(len(cf.set_of_node)))  # every ATSP node once
    back, contiguous = read_back(cf, img)
    assert contiguous and np.array_equal(back, ub)  # LKH's reading of it is the tour it came from


def test_warm_start_keeps_the_process_cold_and_finds_the_optimum(cases):
    """A warm-started solve (initial_tour, in a child process) finds the brute-force optimum,
    is deterministic, and leaves the in-process cold solves as they were: elkai keeps an
    INITIAL_TOUR_FILE between calls in one process, so it must never be set here."""
    inst, best = cases[-1]
    cold = solve(inst, "lkh_noon_bean", seed=1)
    warm = [solve(inst, "lkh_noon_bean", seed=1, initial_tour=True, runs=1, max_trials=20) for _ in range(2)]
    assert warm[0].cost == pytest.approx(best, rel=1e-9)
    assert np.array_equal(warm[0].nodes, warm[1].nodes)
    again = solve(inst, "lkh_noon_bean", seed=1)  # fails with "Cannot open tour file" if the state leaked
    assert np.array_equal(again.nodes, cold.nodes)
