"""The lazy lift-off scheme (motion/lazy.py): every lift-off of the returned tour is planned,
and with an exact GTSP solver the tour is optimal for the exhaustive weights too."""
from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

from propcover.motion.classes import LIFTOFF, LINEAR, NONE, OTHER, assemble_weights
from propcover.motion.lazy import Candidates, evaluate, tour_candidates

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "plugins" / "gtsp"))
from gtsp_cases import brute_force  # noqa: E402

from propcover.plugins.gtsp.artifacts import GTSPInstance  # noqa: E402


def _graph(seed: int, n_sets: int = 5, per_set: int = 2):
    """Random open-path GTSP of the HL kind: a few A edges (a surface chain with gaps), every
    other pair a lift-off candidate with a random true cost ≥ its lower bound, some failing."""
    rng = np.random.default_rng(seed)
    son = np.repeat(np.arange(n_sets), per_set)
    M = len(son)
    X = rng.uniform(0, 1, size=(M, 3))
    klass = np.full((M, M), OTHER, dtype=np.int8)
    klass[son[:, None] == son[None, :]] = NONE
    base = np.zeros((M, M))
    for a, b in itertools.combinations(range(M), 2):
        if son[a] != son[b] and rng.random() < 0.15:
            klass[a, b] = klass[b, a] = LINEAR
            base[a, b] = base[b, a] = np.linalg.norm(X[a] - X[b])
    pairs = [(a, b) for a, b in itertools.combinations(range(M), 2) if klass[a, b] == OTHER]
    lower = np.array([np.linalg.norm(X[a] - X[b]) for a, b in pairs])
    true = lower * rng.uniform(1.0, 3.0, size=len(pairs))
    fails = rng.random(len(pairs)) < 0.25
    cand = Candidates(lower=lower, edges=[(np.array([a]), np.array([b])) for a, b in pairs])
    return son, klass, base, cand, true, fails


def _exact(son: np.ndarray):
    def solve(k: np.ndarray, b: np.ndarray) -> np.ndarray:
        W, _ = assemble_weights(int(son.max()) + 1, k, b, 1e-3)
        best, tours = brute_force(GTSPInstance(set_of_node=son, cost=W, open_path=True, name="lazy"))
        return min(tours, key=lambda t: (t[1], tuple(t[0])))[0]

    return solve


@pytest.mark.parametrize("seed", range(6))
def test_lazy_tour_plans_its_liftoffs_and_is_optimal_for_the_exhaustive_weights(seed):
    son, klass, base, cand, true, fails = _graph(seed)
    calls: list[int] = []

    def plan(ids):
        calls.extend(ids.tolist())
        return [(not fails[c], np.zeros((2, 3)), float(true[c]) if not fails[c] else np.inf, "budget" if fails[c] else "")
                for c in ids]

    solve = _exact(son)
    lazy = evaluate(klass, base, cand, plan, solve, mode="lazy")
    assert len(calls) == len(set(calls))  # nothing planned twice
    nodes = solve(lazy.klass, lazy.base)
    used = tour_candidates(nodes, cand.index(len(son)))
    assert all(lazy.plans[c] is not None and lazy.plans[c][0] for c in used)  # all planned, none failed
    assert len(lazy.planned) < len(cand)  # lazy planned fewer than the paper would

    calls.clear()
    full = evaluate(klass, base, cand, plan, solve, mode="all")
    assert sorted(calls) == list(range(len(cand)))
    W_full, _ = assemble_weights(int(son.max()) + 1, full.klass, full.base, 1e-3)
    opt = W_full[solve(full.klass, full.base)[:-1], solve(full.klass, full.base)[1:]].sum()
    assert W_full[nodes[:-1], nodes[1:]].sum() == pytest.approx(opt, rel=1e-12)


def test_lazy_falls_back_to_planning_everything_after_max_rounds():
    son, klass, base, cand, true, fails = _graph(3)
    fails[:] = False

    def plan(ids):
        return [(True, np.zeros((2, 3)), float(true[c]), "") for c in ids]

    res = evaluate(klass, base, cand, plan, _exact(son), mode="lazy", max_rounds=1)
    assert len(res.planned) == len(cand) and res.rounds[0].get("exhaustive")
    assert (res.klass[cand.edges[0]] == LIFTOFF).all()


def test_unknown_mode_is_refused():
    son, klass, base, cand, *_ = _graph(0)
    with pytest.raises(ValueError, match="lazy"):
        evaluate(klass, base, cand, lambda ids: [], _exact(son), mode="some")


def test_a_quick_solver_in_between_never_decides_the_result():
    """The rounds may use a cheaper solver (here: the worst tour); the loop ends only on a tour
    of the real solver whose lift-offs are all planned."""
    son, klass, base, cand, true, fails = _graph(4)
    exact = _exact(son)

    def worst(k, b):
        W, _ = assemble_weights(int(son.max()) + 1, k, b, 1e-3)
        _, tours = brute_force(GTSPInstance(set_of_node=son, cost=W, open_path=True, name="lazy"))
        return max(tours, key=lambda t: (t[1], tuple(t[0])))[0]

    def plan(ids):
        return [(not fails[c], np.zeros((2, 3)), float(true[c]) if not fails[c] else np.inf, "") for c in ids]

    res = evaluate(klass, base, cand, plan, exact, mode="lazy", quick=worst)
    assert res.rounds[-1]["solver"] == "full" and res.rounds[-1]["planned_now"] == 0
    used = tour_candidates(exact(res.klass, res.base), cand.index(len(son)))
    assert all(res.plans[c] is not None for c in used)


def test_batches_plan_alternatives_of_the_same_group_and_keep_the_result():
    son, klass, base, cand, true, fails = _graph(5)
    fails[:] = False
    cand.group = np.arange(len(cand)) % 3

    def plan(ids):
        return [(True, np.zeros((2, 3)), float(true[c]), "") for c in ids]

    one = evaluate(klass, base, cand, plan, _exact(son), mode="lazy")
    four = evaluate(klass, base, cand, plan, _exact(son), mode="lazy", batch=4)
    assert len(four.rounds) <= len(one.rounds)
    W1, _ = assemble_weights(int(son.max()) + 1, one.klass, one.base, 1e-3)
    W4, _ = assemble_weights(int(son.max()) + 1, four.klass, four.base, 1e-3)
    t1, t4 = _exact(son)(one.klass, one.base), _exact(son)(four.klass, four.base)
    assert W1[t1[:-1], t1[1:]].sum() == pytest.approx(W4[t4[:-1], t4[1:]].sum(), rel=1e-12)
    picked = cand.companions(np.array([0]), np.ones(len(cand), bool), 2)
    assert 0 in picked and len(picked) <= 3 and (cand.group[picked] == cand.group[0]).all()
