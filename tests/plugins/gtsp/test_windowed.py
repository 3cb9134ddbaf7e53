"""gtsp/windowed: windows along a coarse tour give a valid tour near a whole solve, the same
for any executor, with windows that respect their size and fixed ends (plugins/gtsp/windowed.py)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from gtsp_cases import random_instance

from propcover.core.errors import ConfigError
from propcover.core.params import build_params
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.gtsp import check_tour, solve, tour_cost
from propcover.plugins.gtsp.artifacts import GTSPInstance
from propcover.plugins.gtsp.stages import Windowed
from propcover.plugins.gtsp.windowed import (best_nodes, cut_windows, nodes_of, path_from_tour, path_instance,
                                             solve_sub)

INNER = {"plugin": "lkh_noon_bean", "runs": 1, "seed": 3}
LIFT_G, LIFT_H = 1e3, 1e5  # a planned lift-off (hub pair) and any other jump between pieces


def pieces_instance(seed: int = 0, n_pieces: int = 3, rows: int = 4, cols: int = 8) -> GTSPInstance:
    """An LL-GTSP in miniature: ``n_pieces`` grids of points, each point a set of two nodes (two
    IK families, the second a little dearer), moves inside a piece priced by distance, three
    planned lift-offs (hubs) between every two pieces at LIFT_G and every other jump at LIFT_H;
    groups are grid columns (the clusters), open path."""
    rng = np.random.default_rng(seed)
    pts, piece, group = [], [], []
    for p in range(n_pieces):
        for c in range(cols):
            for r in range(rows):
                pts.append((c + 0.1 * rng.standard_normal(), r + 0.1 * rng.standard_normal(), 10.0 * p))
                piece.append(p)
                group.append(p * cols + c)
    pts, piece = np.array(pts), np.array(piece)
    m = len(pts)
    son = np.repeat(np.arange(m), 2)
    xyz = pts[son] + np.tile([[0, 0, 0], [0, 0, 0.3]], (m, 1))
    C = np.linalg.norm(xyz[:, None] - xyz[None], axis=2)
    same = piece[son][:, None] == piece[son][None, :]
    C = np.where(same, C, LIFT_H + C)
    hubs = []
    for p, q in itertools.combinations(range(n_pieces), 2):
        a = rng.choice(np.flatnonzero(piece[son] == p), 3, replace=False)
        b = rng.choice(np.flatnonzero(piece[son] == q), 3, replace=False)
        for u, v in zip(a, b):
            C[u, v] = C[v, u] = LIFT_G + np.linalg.norm(xyz[u] - xyz[v])
            hubs += [u, v]
    np.fill_diagonal(C, 0.0)
    return GTSPInstance(set_of_node=son, cost=C, open_path=True, name="pieces", set_group=np.array(group),
                        hub_nodes=np.unique(hubs))


class TestWindowedContract(StageContract):
    stage_cls = Windowed
    params = {"window_sets": 12, "seam_sets": 2, "inner": INNER}

    def make_inputs(self):
        return {"instance": pieces_instance(1, n_pieces=2, rows=3, cols=6)}


def _serial(fn, items, desc):
    return [fn(x) for x in items]


def test_windows_keep_the_lift_offs_and_stay_near_a_whole_solve():
    inst = pieces_instance(0)
    whole = solve(inst, "lkh_noon_bean", runs=3, seed=1)
    out = run_stage(Windowed, {"window_sets": 20, "seam_sets": 4, "inner": {"plugin": "lkh_noon_bean"}},
                    {"instance": inst})
    tour = out["tour"]
    assert check_tour(inst, tour.nodes) == [] and tour.backend == "windowed/lkh_noon_bean"
    steps = inst.cost[tour.nodes[:-1], tour.nodes[1:]]
    assert (steps >= LIFT_G).sum() == 2 and (steps < LIFT_H).all()  # pieces − 1 lift-offs, all planned ones
    assert tour.cost <= 1.03 * whole.cost
    assert tour.cost == pytest.approx(tour_cost(inst, tour.nodes))


def test_without_hints_or_within_one_window_the_inner_solver_decides():
    inst = random_instance(4, 9)
    inner = solve(inst, "lkh_noon_bean", runs=1, seed=3)
    out = run_stage(Windowed, {"window_sets": 4, "inner": INNER}, {"instance": inst})  # no set_group
    assert out["tour"].nodes.tolist() == inner.nodes.tolist()
    small = pieces_instance(2, n_pieces=2, rows=2, cols=3)  # 12 sets
    inner = solve(small, "lkh_noon_bean", runs=1, seed=3)
    out = run_stage(Windowed, {"window_sets": 12, "inner": INNER}, {"instance": small})
    assert out["tour"].nodes.tolist() == inner.nodes.tolist()


def test_the_tour_is_the_same_in_a_process_pool():
    from propcover.core.executors import make_executor

    inst = pieces_instance(3)
    params = {"window_sets": 16, "seam_sets": 3, "inner": INNER}
    serial = run_stage(Windowed, params, {"instance": inst})["tour"]
    ex = make_executor("process", 2)
    try:
        pooled = run_stage(Windowed, params, {"instance": inst}, executor=ex)["tour"]
    finally:
        ex.close()
    assert pooled.nodes.tolist() == serial.nodes.tolist()


def test_cut_windows_respect_the_size_and_cut_at_the_dearest_step():
    inst = pieces_instance(0)
    coarse = np.arange(0, inst.n_nodes, 2)  # one node per set, sets in order
    weight = np.ones(len(coarse), dtype=np.int64)
    cuts = cut_windows(inst, coarse, weight, 20)
    assert cuts[0][0] == 0 and cuts[-1][1] == len(coarse)
    assert all(a < b and b - a <= 20 for a, b in cuts) and all(b == c for (_, b), (c, _) in zip(cuts, cuts[1:]))
    # the sets are in piece order (32 per piece): the first cut falls at a piece's end or at
    # the dearest step of its range
    step = inst.cost[coarse[:-1], coarse[1:]]
    b = cuts[0][1]
    assert step[b - 1] == step[9:20].max()


def test_a_window_path_runs_from_its_fixed_entry_to_its_fixed_exit():
    inst = pieces_instance(5, n_pieces=1)
    members = inst.sets()
    sets = np.arange(10)
    nodes = nodes_of(members, sets)
    first, last = int(nodes[7]), int(nodes[12])
    enter = np.where(nodes == first, 0.0, np.inf)
    leave = np.where(nodes == last, 0.0, np.inf)
    sub = path_instance(inst, nodes, enter, leave)
    path = path_from_tour(solve_sub((sub, "lkh_noon_bean", {"runs": 1})), nodes)
    assert path[0] == first and path[-1] == last
    assert sorted(inst.set_of_node[path].tolist()) == sets.tolist()


def test_best_nodes_is_the_exhaustive_optimum_for_a_set_order():
    inst = random_instance(7, 5, max_size=3, open_path=True)
    members = inst.sets()
    order = np.array([2, 0, 4, 1, 3])
    got = best_nodes(inst, order, members)
    best = min(tour_cost(inst, np.array(c)) for c in itertools.product(*[members[s] for s in order]))
    assert tour_cost(inst, got) == pytest.approx(best)


def test_quick_uses_the_inner_solvers_quick_budget_and_inner_cannot_be_windowed():
    p = build_params(Windowed.Params, {"inner": {"plugin": "lkh_noon_bean", "runs": 3}}, "tour_gtsp")
    q = Windowed(p).quick().params.inner
    assert q.plugin == "lkh_noon_bean" and q.params.runs == 1 and q.params.rebound == 0
    with pytest.raises(ConfigError, match="inner.plugin = windowed"):
        build_params(Windowed.Params, {"inner": {"plugin": "windowed"}}, "tour_gtsp").validate("tour_gtsp")
