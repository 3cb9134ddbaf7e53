"""Small random GTSP instances and an independent brute-force solver for the gtsp tests."""
from __future__ import annotations

import itertools

import numpy as np

from propcover.plugins.gtsp.artifacts import GTSPInstance


def random_instance(seed: int, n_sets: int, max_size: int = 3, open_path: bool = False,
                    forbid: float = 0.0) -> GTSPInstance:
    """Asymmetric random costs in [1, 100); a share ``forbid`` of edges forbidden (inf)."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, max_size + 1, size=n_sets)
    son = np.repeat(np.arange(n_sets), sizes)
    rng.shuffle(son)
    n = len(son)
    C = rng.uniform(1.0, 100.0, size=(n, n))
    if forbid:
        C[rng.random((n, n)) < forbid] = np.inf
    np.fill_diagonal(C, 0.0)
    return GTSPInstance(set_of_node=son, cost=C, open_path=open_path, name=f"random{seed}")


def brute_force(inst: GTSPInstance) -> tuple[float, list[tuple[np.ndarray, float]]]:
    """Optimal cost and every (tour, cost) by enumerating set orders (set 0 first) and node choices."""
    sets = inst.sets()
    m = len(sets)
    X = np.array(list(itertools.product(*sets)))  # (K, m): node of set j in column j
    C = inst.cost
    best = np.inf
    tours: list[tuple[np.ndarray, float]] = []
    perms = itertools.permutations(range(m)) if inst.open_path else (
        (0,) + p for p in itertools.permutations(range(1, m)))
    for p in perms:
        P = X[:, list(p)]
        cost = C[P[:, :-1], P[:, 1:]].sum(axis=1)
        if not inst.open_path:
            cost = cost + C[P[:, -1], P[:, 0]]
        k = int(np.argmin(cost))
        best = min(best, float(cost[k]))
        tours.extend(zip(P, cost))
    return best, tours
