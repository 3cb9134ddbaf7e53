"""Integer scaling for LKH / files: tier order, within-tier resolution, costs spanning 1e-3 … 1e6."""
from __future__ import annotations

import numpy as np
import pytest
from gtsp_cases import brute_force

from propcover.plugins.gtsp import GTSPInstance, solve
from propcover.plugins.gtsp.common import closed_form
from propcover.plugins.gtsp.glns import construct
from propcover.plugins.gtsp.noon_bean import noon_bean_matrix
from propcover.plugins.gtsp.scaling import find_tier_breaks, lkh_budget, quantize

BUDGET = lkh_budget(100)


def tiered_instance(seed: int, m: int = 6) -> GTSPInstance:
    """The paper's edge classes: A in [1e-3, 1e-2], B = B_1 + ℓ, C = B_2 + ℓ, D = 1e6 (ℓ in [1e-3, 1e-2])."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(2, 4, size=m)
    son = np.repeat(np.arange(m), sizes)
    n = len(son)
    ell = lambda: rng.uniform(1e-3, 1e-2, size=(n, n))  # noqa: E731
    A = ell()
    B1 = m * A.max() + 1e-4
    B = B1 + ell()
    B2 = m * B.max() + 1e-4
    Cc = B2 + ell()
    cls = rng.choice(4, size=(n, n), p=[0.55, 0.25, 0.1, 0.1])
    C = np.choose(cls, [A, B, Cc, np.full((n, n), 1e6)])
    np.fill_diagonal(C, 0.0)
    return GTSPInstance(set_of_node=son, cost=C, name=f"tiered{seed}")


def _int_cost(Q, tour):
    t = np.asarray(tour)
    return int(Q[t, np.roll(t, -1)].sum())


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_tier_compression_keeps_the_optimum(seed):
    inst = tiered_instance(seed)
    assert inst.cost[inst.set_of_node[:, None] != inst.set_of_node].min() < 1e-2
    assert inst.cost.max() == 1e6
    best, tours = brute_force(inst)
    cf = closed_form(inst)
    ub = construct(cf, seed=seed)
    q = quantize(inst.cost, inst.set_of_node, BUDGET, compress_tiers=True, tour=ub)
    # D = 1e6 is either clamped (dearer than the bound tour) or its oversized gap is a tier
    # break that shrinks; the paper-style B_1, B_2 are already as tight as the rule allows
    assert q.clamped or any(b["gap"] > 1e5 and b["compressed_gap"] < 100 for b in q.breaks)
    q2 = quantize(inst.cost, inst.set_of_node, BUDGET, compress_tiers=True)  # no bound: compression alone
    assert any(b["gap"] > 1e5 and b["compressed_gap"] < 100 for b in q2.breaks)
    assert q2.resolution < 1e-5  # file budget: (m+1)·max < forbidden
    assert q.resolution < 1e-6  # within-tier resolution [cost units]: 1e-3 edges kept to 0.1 %
    ub_cost = float(inst.cost[ub, np.roll(ub, -1)].sum())
    if ub_cost < 1e6:  # the 1e6 edges cannot be in an optimal tour: clamped to "forbidden"
        inter = inst.set_of_node[:, None] != inst.set_of_node[None, :]
        assert q.clamped > 0 and (q.Q[inter & (inst.cost == 1e6)] == q.forbidden).all()
    icost = np.array([_int_cost(q.Q, t) for t, _ in tours])
    fcost = np.array([c for _, c in tours])
    # the integer optimum is a float optimum up to the stated rounding bound m·resolution
    assert fcost[icost == icost.min()].max() <= best + inst.n_sets * q.resolution
    # LKH on these integers (no float polish) finds it too
    t = solve(inst, "lkh_noon_bean", polish=False, seed=seed)
    assert t.cost <= best + inst.n_sets * q.resolution


def test_linear_scaling_alone_loses_the_cheap_tier():
    """Without compression or clamping, 1e6 in a 1e7 budget leaves a resolution coarser than the A tier."""
    lost = 0
    for seed in range(4):
        inst = tiered_instance(seed)
        best, tours = brute_force(inst)
        q = quantize(inst.cost, inst.set_of_node, BUDGET, compress_tiers=False)
        assert q.resolution > 1e-2
        icost = np.array([_int_cost(q.Q, t) for t, _ in tours])
        fcost = np.array([c for _, c in tours])
        lost += fcost[icost == icost.min()].max() > best + 1e-9
    assert lost >= 1


def test_order_of_all_costs_is_kept():
    rng = np.random.default_rng(5)
    n = 40
    son = np.arange(n) % 8
    C = 10 ** rng.uniform(-3, 6, size=(n, n))  # log-uniform 1e-3 … 1e6, no tiers by construction
    q = quantize(C, son, BUDGET, compress_tiers=True)
    inter = son[:, None] != son[None, :]
    c, qq = C[inter], q.Q[inter]
    order = np.argsort(c, kind="stable")
    assert (np.diff(qq[order]) >= 0).all()  # monotone: c1 < c2 ⇒ q1 ≤ q2
    assert qq.max() * (8 + 1) < q.forbidden


def test_tier_dominance_survives_in_integers():
    inst = tiered_instance(7, m=8)
    q = quantize(inst.cost, inst.set_of_node, BUDGET, compress_tiers=True)
    inter = inst.set_of_node[:, None] != inst.set_of_node[None, :]
    c, qq = inst.cost[inter], q.Q[inter]
    m = inst.n_sets
    for b in q.breaks:
        lower = qq[c <= b["below"] + q.offset].max()
        upper = qq[c >= b["above"] + q.offset].min()
        assert upper > m * lower  # one upper-tier edge outweighs a whole tour of lower ones
        assert b["compressed_gap"] <= b["gap"]


def test_tier_breaks_rule():
    # {0, 1, 2} | {100}: 98 > 3·(2 + 0) → one break; {0, 1} | {5, 7}: 4 > 3·(1 + 2)? no
    assert find_tier_breaks(np.array([0.0, 1.0, 2.0, 100.0]), 3) == [(2, 98.0)]
    assert find_tier_breaks(np.array([0.0, 1.0, 5.0, 7.0]), 3) == []


def test_integer_costs_stay_exact():
    rng = np.random.default_rng(9)
    n = 30
    son = np.arange(n) % 6
    C = rng.integers(3, 500, size=(n, n)).astype(float)
    q = quantize(C, son, BUDGET, compress_tiers=True)
    inter = son[:, None] != son[None, :]
    assert q.scale == int(q.scale) and q.scale >= 1
    assert np.array_equal(q.Q[inter], ((C[inter] - q.offset) * q.scale).astype(np.int64))


def test_noon_bean_weights_fit_lkh():
    inst = tiered_instance(11, m=40)
    cf = closed_form(inst)
    ub = construct(cf, seed=0)
    q = quantize(inst.cost, inst.set_of_node, BUDGET, tour=ub)
    ub_int = _int_cost(q.Q, ub)
    A, succ = noon_bean_matrix(cf, q, ub_int)
    assert A.max() <= BUDGET
    assert (A[np.arange(len(succ)), succ] == 0).all()
    inter = cf.set_of_node[:, None] != cf.set_of_node[None, :]
    assert A[inter].min() > ub_int  # every inter-set arc carries the shift M = UB + 1


@pytest.mark.parametrize("seed", range(6))
def test_noon_bean_weights_fit_lkh_with_many_rounded_edges(seed):
    """The integer UB may exceed s·UB by up to m/2 (rounding): the budget keeps room for that."""
    rng = np.random.default_rng(seed)
    m = 400
    son = np.arange(m)
    C = rng.uniform(0, 1e6, size=(m, m))  # scale s < 1: fractional products, rounding both ways
    np.fill_diagonal(C, 0.0)
    inst = GTSPInstance(set_of_node=son, cost=C)
    cf = closed_form(inst)
    ub = np.arange(m)  # any feasible tour is a valid bound
    q = quantize(inst.cost, son, BUDGET, tour=ub)
    assert q.scale < 1
    A, _ = noon_bean_matrix(cf, q, _int_cost(q.Q, ub))
    assert A.max() <= BUDGET


def boustrophedon(rows: int, cols: int) -> np.ndarray:
    """Closed tour of a rows × cols grid (rows even): row 0 left to right, rows 1.. snaking
    over columns cols−1 … 1, then up column 0. Node id = row · cols + column."""
    cyc = [(0, c) for c in range(cols)]
    for r in range(1, rows):
        cyc += [(r, c) for c in (range(cols - 1, 0, -1) if r % 2 else range(1, cols))]
    cyc += [(r, 0) for r in range(rows - 1, 0, -1)]
    return np.array([r * cols + c for r, c in cyc])


def grid_instance(rows: int = 6, cols: int = 5, seed: int = 0) -> tuple[GTSPInstance, float]:
    """A blade-like LL instance: grid points, contact edges (E) to the 8 neighbours costing
    0.1·distance + 0.35·|row change| (the isoline term), a few lift-off edges (G) at
    B_2 + ℓ with ℓ up to 4e4, and B_3 (H) elsewhere. Returns it and its optimal cost: a
    closed boustrophedon, the shortest closed tour (every tour pays 0.1 per step and
    changes rows at least 2·(rows − 1) times)."""
    rng = np.random.default_rng(seed)
    xy = np.array([(r, c) for r in range(rows) for c in range(cols)], float)
    n = len(xy)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    E = (d > 0) & (d < 1.5)
    W = np.zeros((n, n))
    W[E] = (0.1 * d + 0.35 * np.abs(xy[:, None, 0] - xy[None, :, 0]))[E]
    G = ~E & (rng.random((n, n)) < 0.05)
    G = (G | G.T) & ~np.eye(n, dtype=bool)
    ell = rng.uniform(0, 4e4, (n, n))
    W[G] = n * W[E].max() + 1e-3 + ((ell + ell.T) / 2)[G]
    H = ~E & ~G & ~np.eye(n, dtype=bool)
    W[H] = n * W[G].max() + 1e-3
    assert rows % 2 == 0  # a closed boustrophedon exists
    optimum = 0.1 * n + 0.35 * 2 * (rows - 1)
    return GTSPInstance(set_of_node=np.arange(n), cost=W, name="grid"), optimum


def test_a_forbidden_arc_never_beats_the_bound_tour():
    """With a clamped bound (no edge above UB), a forbidden arc must still cost more than
    any tour can save: forbidden − M ≥ s·UB (M = the Noon–Bean shift)."""
    inst, optimum = grid_instance()
    cf = closed_form(inst)
    ub = boustrophedon(6, 5)  # E edges only: nothing above its cost may be used
    assert float(inst.cost[ub, np.roll(ub, -1)].sum()) == pytest.approx(optimum)
    C = np.where(cf.forbidden, np.inf, cf.W)
    q = quantize(C, cf.set_of_node, BUDGET, tour=ub)
    assert q.clamped > 0
    ub_int = _int_cost(q.Q, ub)
    A, _ = noon_bean_matrix(cf, q, ub_int)
    M = ub_int + 1
    assert q.forbidden - M >= ub_int - inst.n_sets  # a forbidden arc outweighs every saving (rounding: m)
    allowed = A[(A < q.forbidden) & (cf.set_of_node[:, None] != cf.set_of_node[None, :])]
    assert allowed.max() < q.forbidden and allowed.min() >= M


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rebound_finds_the_contact_tier_optimum_from_a_bad_bound(seed):
    """A first bound through B_3 edges leaves the contact edges below one integer step; the
    re-bound pass, bounded by the first pass's tour, resolves them and finds the optimum."""
    from propcover.plugins.gtsp.common import cycle_cost
    from propcover.plugins.gtsp.noon_bean import LKHOptions, solve_noon_bean

    inst, optimum = grid_instance()
    cf = closed_form(inst)
    bad = np.random.default_rng(seed).permutation(inst.n_nodes)
    one, st1 = solve_noon_bean(cf, LKHOptions(polish=False, rebound=0, seed=seed), bad)
    assert st1.passes[0]["resolution"] > 0.35  # coarser than the isoline term itself
    two, st2 = solve_noon_bean(cf, LKHOptions(polish=False, rebound=1, seed=seed), bad)
    assert len(st2.passes) == 2 and st2.passes[1]["resolution"] < 1e-3
    assert cycle_cost(cf.W, two) == pytest.approx(optimum)
    assert cycle_cost(cf.W, one) > optimum + 0.1  # the single coarse pass did not get there
    assert cycle_cost(cf.W, two) <= cycle_cost(cf.W, one)
