"""Lazy evaluation of a GTSP's lift-off edges (classes C of eq. 6, G of eq. 7).

The paper plans every candidate lift-off with RRT-Connect before the GTSP is solved; a tour
uses a handful of them. The lazy scheme (as in LazyPRM, Bohlin & Kavraki 2000) gives every unplanned candidate an admissible lower bound of its cost
(‖ξ_a − ξ_b‖_A: no lift-off path is shorter than the straight line in ‖·‖_A), solves, plans
only the candidates the tour uses, puts their planned cost (or, on failure, the class above)
in, and solves again, until every lift-off of the tour is planned. With an exact GTSP solver
the tour is then optimal for the exhaustive weights too (its cost is exact, every other
tour's is bounded from below), up to the constant of the class above lift-offs (B_3 of
``classes.assemble_weights``), which grows with the largest lift-off cost and so can only be
larger in the exhaustive instance. ``mode="all"`` is the paper's exhaustive evaluation.

The loop is a function of its inputs: candidates are planned in id order with seeds from
their ids, and the solver is deterministic, so the rounds and the result do not depend on
timing or worker count.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.motion.classes import LIFTOFF

UNPLANNED, PLANNED, FAILED = 0, 1, 2
Plan = tuple[bool, np.ndarray, float, str]  # (ok, path, ℓ, reason) as motion.parallel returns


@dataclass
class Candidates:
    """Candidate lift-offs: what the planner connects and which GTSP edges each one costs.

    ``edges[c]`` = (a, b) node arrays of the GTSP pairs that get candidate c's cost (HL: every
    family pair of a cluster pair; LL: one node pair); ``lower[c]`` ≤ any planned ℓ of c."""

    lower: np.ndarray  # (P,) admissible lower bound of ℓ per candidate
    edges: list[tuple[np.ndarray, np.ndarray]]
    group: np.ndarray | None = None  # (P,) int: candidates that are alternatives of one another

    def companions(self, ids: np.ndarray, unplanned: np.ndarray, batch: int) -> np.ndarray:
        """``ids`` and, for each of their groups, the ``batch`` unplanned candidates of the group
        with the smallest lower bounds (ties: smaller id): when a tour takes one lift-off between
        two components or pieces, its alternatives are what the next round would ask for."""
        if self.group is None or batch <= 1 or not len(ids):
            return np.asarray(ids, dtype=np.int64)
        out = set(np.asarray(ids).tolist())
        for g in np.unique(self.group[ids]).tolist():
            mem = np.flatnonzero((self.group == g) & unplanned)
            out.update(mem[np.lexsort((mem, self.lower[mem]))[:batch]].tolist())
        return np.array(sorted(out), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.lower)

    def index(self, n_nodes: int) -> np.ndarray:
        """(M, M) int32: the candidate of each GTSP pair, −1 where none."""
        idx = np.full((n_nodes, n_nodes), -1, dtype=np.int32)
        for c, (a, b) in enumerate(self.edges):
            idx[a, b] = idx[b, a] = c
        return idx


def pair_groups(label_a: np.ndarray, label_b: np.ndarray) -> np.ndarray:
    """One group id per candidate from the labels of its two ends (components, pieces),
    the same for (x, y) and (y, x): candidates joining the same two parts are alternatives."""
    la, lb = np.asarray(label_a, dtype=np.int64), np.asarray(label_b, dtype=np.int64)
    n = int(max(la.max(), lb.max())) + 1 if len(la) else 1
    return np.minimum(la, lb) * n + np.maximum(la, lb)


@dataclass
class LazyResult:
    """The plans (None: never planned), the classes/costs of the last round, and a log per round."""

    plans: list[Plan | None]
    klass: np.ndarray
    base: np.ndarray
    rounds: list[dict[str, Any]] = field(default_factory=list)

    @property
    def planned(self) -> np.ndarray:
        """Ids of the candidates that were planned, ascending."""
        return np.array([c for c, r in enumerate(self.plans) if r is not None], dtype=np.int64)


def apply_plans(klass: np.ndarray, base: np.ndarray, cand: Candidates, plans: list[Plan | None]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Copies of klass/base with every candidate's edges in class LIFTOFF at its planned cost
    (or its lower bound while unplanned); a failed candidate's edges keep their class (D / H)."""
    k, b = klass.copy(), base.copy()
    for c, (a, bb) in enumerate(cand.edges):
        r = plans[c]
        if r is not None and not r[0]:
            continue
        cost = cand.lower[c] if r is None else r[2]
        k[a, bb] = k[bb, a] = LIFTOFF
        b[a, bb] = b[bb, a] = cost
    return k, b


def tour_candidates(nodes: np.ndarray, index: np.ndarray, open_path: bool = True) -> np.ndarray:
    """The candidates whose edges a tour (node sequence) uses, ascending and unique."""
    nodes = np.asarray(nodes, dtype=np.int64)
    if len(nodes) < 2:
        return np.zeros(0, dtype=np.int64)
    u, v = nodes[:-1], nodes[1:]
    if not open_path:
        u, v = np.append(u, nodes[-1]), np.append(v, nodes[0])
    c = index[u, v]
    return np.unique(c[c >= 0]).astype(np.int64)


def evaluate(klass: np.ndarray, base: np.ndarray, cand: Candidates, plan: Callable[[np.ndarray], list[Plan]],
             solve: Callable[[np.ndarray, np.ndarray], np.ndarray], mode: str = "lazy", max_rounds: int = 20,
             open_path: bool = True, quick: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
             batch: int = 1) -> LazyResult:
    """Plan the candidates the tours use (``mode="lazy"``) or all of them (``"all"``).

    ``plan(ids)`` plans candidates ``ids`` (ascending) and returns one Plan each; ``solve(klass,
    base)`` returns the tour's node sequence on those classes/costs. ``quick`` (optional): a
    cheaper solver for the rounds in between; once its tour needs nothing new, ``solve``
    confirms (and if its tour uses an unplanned candidate, the rounds go on), so the result is
    always a ``solve`` tour whose lift-offs are planned. ``batch``: with each candidate a tour
    needs, its ``batch`` best unplanned alternatives of its group are planned too (fewer rounds,
    busier workers; the stopping rule is the same). At most ``max_rounds`` rounds; if a tour
    still uses an unplanned candidate then, every candidate left is planned (the exhaustive
    answer) and solved once more. Returns the classes/costs the last ``solve`` saw (the
    caller's instance).
    """
    if mode not in ("lazy", "all"):
        raise ValueError(f"lift-off evaluation mode {mode!r} is not 'lazy' or 'all'")
    P = len(cand)
    plans: list[Plan | None] = [None] * P
    rounds: list[dict[str, Any]] = []

    def run(ids: np.ndarray) -> None:
        for c, r in zip(ids.tolist(), plan(ids)):
            plans[c] = r

    if mode == "all" or P == 0:
        if P:
            run(np.arange(P, dtype=np.int64))
        k, b = apply_plans(klass, base, cand, plans)
        return LazyResult(plans, k, b, rounds)
    index = cand.index(klass.shape[0])

    def unplanned(nodes: np.ndarray) -> tuple[int, np.ndarray]:
        used = tour_candidates(nodes, index, open_path)
        return int(len(used)), np.array([c for c in used.tolist() if plans[c] is None], dtype=np.int64)

    while True:
        k, b = apply_plans(klass, base, cand, plans)
        which = "quick" if quick is not None else "full"
        n_used, todo = unplanned((quick or solve)(k, b))
        if not len(todo) and quick is not None:  # the real solver confirms
            which = "full"
            n_used, todo = unplanned(solve(k, b))
        rounds.append({"round": len(rounds) + 1, "solver": which, "tour_liftoffs": n_used,
                       "planned_now": int(len(todo))})
        if not len(todo):
            return LazyResult(plans, k, b, rounds)
        todo = cand.companions(todo, np.array([r is None for r in plans]), batch)
        rounds[-1]["planned_now"] = int(len(todo))
        if len(rounds) >= max_rounds:  # the exhaustive answer for what is left
            todo = np.array([c for c in range(P) if plans[c] is None], dtype=np.int64)
            rounds[-1]["planned_now"] = int(len(todo))
            rounds[-1]["exhaustive"] = True
            quick = None  # the next solve is the last
        run(todo)
        failed = sum(1 for c in todo.tolist() if not plans[c][0])
        if failed:
            rounds[-1]["failed"] = failed


def planner_summary(stats: dict[str, Any]) -> str:
    """``12 of 224 lift-off candidates planned (3 failed) in 4 lazy rounds`` from a builder's stats."""
    n, P, f = stats["planner_calls"], stats.get("liftoff_candidates", stats["planner_calls"]), stats["planner_failures"]
    rounds = stats.get("lazy_rounds") or []
    how = f" in {len(rounds)} lazy round(s)" if rounds else ""
    return f"{n} of {P} lift-off candidates planned ({f} failed){how}"
