"""Lift-off planner ``straight_shortcut`` (ablation): the straight segment if it is valid,
else RRT-Connect (OMPL, unsimplified) followed by a seeded random shortcutting in numpy.

Deterministic for a fixed seed whenever RRT-Connect is (see ``ompl_rrt_connect``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from propcover.core.params import param
from propcover.plugins.liftoff import LiftoffResult, register_planner
from propcover.plugins.liftoff.ompl_rrt_connect import RRTConnectParams, RRTConnectPlanner, ompl_seed, plan_guarded

NAME = "straight_shortcut"


@dataclass
class StraightShortcutParams:
    time_limit_s: float = param(2.0, gt=0.0, help="RRT-Connect time limit when the straight line fails [s]")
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
        self.rrt = RRTConnectPlanner(RRTConnectParams(time_limit_s=params.time_limit_s, seed=params.seed,
                                                      range=params.range, simplify=False), checker)

    def _solve(self, a: np.ndarray, b: np.ndarray, seed: int) -> tuple[np.ndarray | None, dict]:
        if self.checker.motion_valid(a, b):
            return np.stack([a, b]), {"straight": True}
        Q, stats = self.rrt._solve(a, b, seed, simplify=False)
        stats["straight"] = False
        if Q is None:
            return None, stats
        rng = np.random.default_rng(ompl_seed(self.params.seed, seed))
        return shortcut(Q, self.checker.motion_valid, self.params.shortcut_attempts, rng), stats

    def plan(self, xi_a: np.ndarray, xi_b: np.ndarray, seed: int = 0) -> LiftoffResult:
        return plan_guarded(self, xi_a, xi_b, seed, lambda a, b: self._solve(a, b, seed))


register_planner(NAME, StraightShortcutParams, StraightShortcutPlanner, "straight line if valid, else RRT-Connect + shortcut")
