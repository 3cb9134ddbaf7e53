"""Lift-off planner ``straight_shortcut`` (ablation): the straight segment if it is valid,
else RRT-Connect (OMPL, unsimplified) followed by a seeded random shortcutting in numpy.

Termination and seeds as in ``ompl_rrt_connect``: RRT-Connect stops on its budget of
states checked (``max_states_checked``), the shortcutting after ``shortcut_attempts``
trials, drawn from a Generator seeded with ``derive_seed(seed, call seed, "shortcut")``;
``safety_time_s`` only fails the node if it fires.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from propcover.core.budget import SafetyClock
from propcover.core.seeds import derive_seed
from propcover.core.params import param
from propcover.core.registry import register
from propcover.plugins.liftoff import LiftoffPlanner, LiftoffResult
from propcover.plugins.liftoff.ompl_rrt_connect import RRTConnectParams, RRTConnectPlanner, plan_guarded

NAME = "straight_shortcut"


@dataclass
class StraightShortcutParams:
    max_states_checked: int = param(200_000, ge=1, help="budget of RRT-Connect when the straight line fails: "
                                                          "configurations checked; no path by then = failure")
    safety_time_s: float = param(120.0, gt=0.0, semantic=False,
                                 help="wall-clock safety net per query [s]: reaching it fails the node")
    seed: int = param(0, ge=0, help="base seed, combined with the seed of each plan() call")
    range: float = param(0.0, ge=0.0, help="RRT-Connect extension length in C-space (0 = OMPL default)")
    shortcut_attempts: int = param(200, ge=0, help="random shortcut attempts after RRT-Connect")


def shortcut(Q: np.ndarray, motion_valid: Any, attempts: int, rng: np.random.Generator) -> np.ndarray:
    """Random shortcutting: replace waypoints i+1..j−1 by the straight segment i → j when valid."""
    Q = np.asarray(Q, float)
    for _ in range(attempts):
        if len(Q) <= 2:
            break
        i, j = sorted(rng.choice(len(Q), size=2, replace=False))
        if j - i < 2:
            continue
        if motion_valid(Q[i], Q[j]):
            Q = np.concatenate([Q[: i + 1], Q[j:]])
    return Q


class StraightShortcutPlanner:
    name = NAME

    def __init__(self, params: StraightShortcutParams, checker: Any) -> None:
        self.params = params
        self.checker = checker
        self.rrt = RRTConnectPlanner(RRTConnectParams(max_states_checked=params.max_states_checked,
                                                      safety_time_s=params.safety_time_s, seed=params.seed,
                                                      range=params.range, simplify=False), checker)

    def _solve(self, a: np.ndarray, b: np.ndarray, seed: int, clock: SafetyClock) -> tuple[np.ndarray | None, dict]:
        if self.checker.motion_valid(a, b):
            return np.stack([a, b]), {"straight": True}
        Q, stats = self.rrt._solve(a, b, seed, simplify=False, clock=clock)
        stats["straight"] = False
        if Q is None:
            return None, stats
        rng = np.random.default_rng(derive_seed(self.params.seed, int(seed), "shortcut"))
        return shortcut(Q, self.checker.motion_valid, self.params.shortcut_attempts, rng), stats

    def plan(self, xi_a: np.ndarray, xi_b: np.ndarray, seed: int = 0) -> LiftoffResult:
        clock = SafetyClock(self.params.safety_time_s)
        return plan_guarded(self, xi_a, xi_b, seed, lambda a, b: self._solve(a, b, seed, clock))


@register
class StraightShortcut(LiftoffPlanner):
    """Ablation: the straight segment if valid, else RRT-Connect and random shortcuts."""

    name = NAME
    Params = StraightShortcutParams
    description = "straight line if valid, else RRT-Connect + shortcut"

    def planner(self, checker: Any) -> StraightShortcutPlanner:
        return StraightShortcutPlanner(self.params, checker)
