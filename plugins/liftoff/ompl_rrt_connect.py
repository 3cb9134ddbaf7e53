"""Lift-off planner ``ompl_rrt_connect``: OMPL 2.0.1 RRT-Connect in the robot's full C-space.

Validity of a state = position limits ∧ clearance (2e) ≥ d_safe ∧ d_O > 0 (SDF, no-go
regions included), i.e. ``CollisionChecker.valid``. Motions are checked by a Python
``ob.MotionValidator`` that hands the whole segment to ``CollisionChecker.motion_valid``
(one batched numpy call, resolution tied to the SDF: see the checker), so OMPL's own
per-state discretisation is not used. The solution is simplified with OMPL's
``PathSimplifier.simplifyMax`` (shortcutting and vertex reduction through the same
motion validator) and re-checked segment by segment before it is returned.

Seeds: OMPL's RNG is global; ``ou.RNG.setSeed`` is called before the planner and
simplifier are made, with seed = 1 + (params.seed · 1,000,003 + call seed) mod 2³¹. For a
fixed seed the path is reproducible when the planner finds it before the time limit
(RRT-Connect stops at the first solution); a query that ends on the time limit depends
on the machine's speed.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.plugins.liftoff import LiftoffResult, path_length, register_planner

NAME = "ompl_rrt_connect"


@dataclass
class RRTConnectParams:
    time_limit_s: float = param(2.0, gt=0.0, help="OMPL solve time limit per query [s]")
    seed: int = param(0, ge=0, help="base seed, combined with the seed of each plan() call")
    range: float = param(0.0, ge=0.0, help="RRT-Connect extension length in C-space (0 = OMPL default)")
    simplify: bool = param(True, help="shortcut and reduce the path with OMPL's PathSimplifier")


def ompl_seed(base: int, call: int) -> int:
    """A positive 31-bit OMPL seed from the config seed and the call seed."""
    return 1 + (int(base) * 1_000_003 + int(call)) % (2**31 - 2)


def state_reason(checker: Any, xi: np.ndarray, which: str) -> str:
    """Why ``xi`` is not a valid configuration (for failure records)."""
    xi = np.asarray(xi, float)
    if xi.shape != (checker.n,) or not np.all(np.isfinite(xi)):
        return f"{which} configuration must be {checker.n} finite numbers, got {xi.tolist()}"
    kin = checker.kin
    if not bool(kin.within_limits(xi)):
        bad = [checker.robot.dof_names[i] for i in range(checker.n)
               if not (checker.robot.pos_lower[i] <= xi[i] <= checker.robot.pos_upper[i])]
        return f"{which} configuration outside the position limits of {bad}"
    if checker.robot.floating_base:
        c = float(kin.clearance(xi))
        if c < checker.d_safe:
            return f"{which} configuration violates the clearance (2e): {c:.3f} m < d_safe {checker.d_safe} m"
    return f"{which} configuration in collision: d_O = {checker.d_O(xi):.4f} m"


_SEGMENT_VALIDATOR: type | None = None


def segment_validator_class() -> type:
    """The ob.MotionValidator subclass (made once: OMPL is imported lazily)."""
    global _SEGMENT_VALIDATOR
    if _SEGMENT_VALIDATOR is None:
        from ompl import base as ob

        class SegmentValidator(ob.MotionValidator):
            """Checks a whole segment in one batched call of CollisionChecker.motion_valid.

            Holds no reference to the SpaceInformation (a C++/Python cycle nanobind
            reports as a leak at exit).
            """

            def __init__(self, si: Any, checker: Any, stats: dict) -> None:
                super().__init__(si)
                self.checker, self.n, self.stats = checker, checker.n, stats

            def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:  # noqa: N802 - OMPL's name
                self.stats["motion_calls"] += 1
                n = self.n
                return bool(self.checker.motion_valid(np.array(s1[0:n]), np.array(s2[0:n])))

        _SEGMENT_VALIDATOR = SegmentValidator
    return _SEGMENT_VALIDATOR


class RRTConnectPlanner:
    """RRT-Connect (OMPL) with batched segment checks; see the module doc."""

    name = NAME

    def __init__(self, params: RRTConnectParams, checker: Any) -> None:
        self.params = params
        self.checker = checker
        lo, hi = np.asarray(checker.robot.pos_lower, float), np.asarray(checker.robot.pos_upper, float)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ConfigError(f"{NAME} plans inside the position limits, which must be finite; got "
                              f"{lo.tolist()} .. {hi.tolist()}")
        self.lower, self.upper = lo, hi

    # ------------------------------------------------------------------ OMPL plumbing
    def _solve(self, a: np.ndarray, b: np.ndarray, seed: int, simplify: bool) -> tuple[np.ndarray | None, dict]:
        """Seed OMPL's RNG (quietly) and solve; OMPL's log level is restored afterwards."""
        from ompl import util as ou

        previous = ou.getLogLevel()
        try:
            ou.setLogLevel(ou.LogLevel.LOG_NONE)  # setSeed logs an error after the first RNG; harmless here
            ou.RNG.setSeed(ompl_seed(self.params.seed, seed))
            ou.setLogLevel(ou.LogLevel.LOG_WARN)
            return self._solve_seeded(a, b, simplify)
        finally:
            ou.setLogLevel(previous)

    def _solve_seeded(self, a: np.ndarray, b: np.ndarray, simplify: bool) -> tuple[np.ndarray | None, dict]:
        from ompl import base as ob
        from ompl import geometric as og

        ck, n, p = self.checker, self.checker.n, self.params
        stats = {"state_calls": 0, "motion_calls": 0}

        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(self.lower[i]))
            bounds.setHigh(i, float(self.upper[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)

        def is_valid(state) -> bool:
            stats["state_calls"] += 1
            return bool(ck.valid(np.array(state[0:n])))

        ss.setStateValidityChecker(is_valid)
        si = ss.getSpaceInformation()
        mv = segment_validator_class()(si, ck, stats)
        si.setMotionValidator(mv)
        start, goal = space.allocState(), space.allocState()
        start[0:n] = [float(v) for v in a]
        goal[0:n] = [float(v) for v in b]
        ss.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(si)
        if p.range > 0:
            planner.setRange(p.range)
        ss.setPlanner(planner)
        ss.setup()
        t0 = time.perf_counter()
        ss.solve(p.time_limit_s)
        stats["solve_s"] = time.perf_counter() - t0
        if not ss.haveExactSolutionPath():
            return None, stats
        path = ss.getSolutionPath()
        stats["raw_waypoints"] = int(path.getStateCount())
        if simplify:
            t1 = time.perf_counter()
            og.PathSimplifier(si).simplifyMax(path)  # runs to convergence: no time dependence
            stats["simplify_s"] = time.perf_counter() - t1
        Q = np.array([path.getState(i)[0:n] for i in range(path.getStateCount())], dtype=float)
        del mv, ss  # keep the validator alive until OMPL is done with it
        return Q, stats

    # ------------------------------------------------------------------ API
    def plan(self, xi_a: np.ndarray, xi_b: np.ndarray, seed: int = 0) -> LiftoffResult:
        """A collision-free path from ``xi_a`` to ``xi_b``, or a recorded failure (never raises)."""
        return plan_guarded(self, xi_a, xi_b, seed, lambda a, b: self._solve(a, b, seed, self.params.simplify))


def plan_guarded(planner: Any, xi_a: np.ndarray, xi_b: np.ndarray, seed: int, solve: Any) -> LiftoffResult:
    """Shared wrapper: endpoint checks, timing, exact endpoints, re-check, failures as results."""
    ck = planner.checker
    n = ck.n
    t0 = time.perf_counter()
    checked0 = ck.states_checked
    empty = np.zeros((0, n))

    def fail(reason: str, stats: dict | None = None) -> LiftoffResult:
        return LiftoffResult(False, empty, float("inf"), time.perf_counter() - t0, reason, planner.name,
                             ck.states_checked - checked0, stats or {})

    try:
        a, b = np.asarray(xi_a, float).reshape(-1), np.asarray(xi_b, float).reshape(-1)
        for x, which in ((a, "start"), (b, "goal")):
            if x.shape != (n,) or not np.all(np.isfinite(x)) or not bool(ck.valid(x)):
                return fail(state_reason(ck, x, which))
        Q, stats = solve(a, b)
        if Q is None:
            return fail(f"no path found within {getattr(planner.params, 'time_limit_s', '?')} s", stats)
        Q[0], Q[-1] = a, b  # exact endpoints (OMPL copies them; make it explicit)
        if not ck.path_valid(Q):
            return fail("planner output failed the independent segment re-check", stats)
        secs = time.perf_counter() - t0
        checked = ck.states_checked - checked0
        stats["checks_per_s"] = checked / secs if secs > 0 else 0.0
        return LiftoffResult(True, Q, path_length(Q), secs, "", planner.name, checked, stats)
    except Exception as exc:  # noqa: BLE001 - a planner failure is recorded, never raised
        return fail(f"planner error: {type(exc).__name__}: {exc}")


register_planner(NAME, RRTConnectParams, RRTConnectPlanner, "OMPL RRT-Connect, batched segment checks, simplified")
