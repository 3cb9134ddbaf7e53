"""Lift-off planner ``ompl_rrt_connect``: OMPL 2.0.1 RRT-Connect in the robot's full C-space.

Validity of a state = position limits ∧ clearance (2e) ≥ d_safe ∧ d_O > 0 (SDF, no-go
regions included), i.e. ``CollisionChecker.valid``. Motions are checked by a Python
``ob.MotionValidator`` that hands the whole segment to ``CollisionChecker.motion_valid``
(one batched numpy call, resolution tied to the SDF: see the checker), so OMPL's own
per-state discretisation is not used. The solution is simplified with OMPL's
``PathSimplifier.simplify`` (shortcutting, B-spline smoothing and vertex reduction through
the same validators) and re-checked segment by segment before it is returned.

Termination: a deterministic budget, never the clock. RRT-Connect runs under an
``ob.PlannerTerminationCondition`` (a Python callable OMPL evaluates every iteration) that
stops it once the collision checker has evaluated ``max_states_checked`` configurations
for this query (``CollisionChecker.states_checked``: states of the validity checks plus
the samples of the motion checks). No path by then is a recorded failure ("no path found
within the budget of N states checked"). The simplifier runs under the same kind of
condition with its own budget, ``simplify_max_states_checked`` (it stops earlier when it
converges). ``safety_time_s`` is a wall-clock safety net for the whole query only: if it
fires, the query raises ``SafetyTimeExceeded`` and the node fails, so a load-dependent
path is never returned or cached (it is not part of the cache key for that reason).

Seeds: OMPL's RNGs draw their seeds from one global seed generator. Before a query makes
its space, planner and simplifier, ``ou.RNG.setSeed`` resets that generator to
``derive_seed(params.seed, call seed)`` (``core.seeds``; the call seed comes from the
stage's params and the ids of the two configurations, ``connector.parallel.pair_seed``).
In OMPL 2.0.1 a reset gives the same RNG seeds whether or not RNGs were made before
(checked: first query of a process, after others, in a pool worker), so the path depends
on (params, call seed, endpoints) only.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from propcover.core.budget import SafetyClock
from propcover.core.errors import ConfigError, SafetyTimeExceeded
from propcover.core.seeds import derive_seed
from propcover.core.params import param
from propcover.core.registry import register
from propcover.plugins.liftoff import LiftoffPlanner, LiftoffResult, path_length

NAME = "ompl_rrt_connect"
BACKOFF_ITERS = 30  # damped least-squares steps to the backed-off tool pose (retract_m)
BACKOFF_W_ORIENT = 0.2  # weight of the tool-axis residual against the position's [m per unit]


@dataclass
class RRTConnectParams:
    max_states_checked: int = param(200_000, ge=1, help="budget of one RRT-Connect solve: configurations the "
                                                          "collision checker may evaluate; no path by then = failure")
    simplify_max_states_checked: int = param(100_000, ge=0, help="budget of the PathSimplifier on a found path "
                                                                   "(it stops earlier when it converges)")
    safety_time_s: float = param(120.0, gt=0.0, semantic=False,
                                 help="wall-clock safety net per query [s]: reaching it fails the node "
                                      "(SafetyTimeExceeded); it never decides a result")
    seed: int = param(0, ge=0, help="base seed, combined with the seed of each plan() call")
    range: float = param(0.0, ge=0.0, help="RRT-Connect extension length in C-space (0 = OMPL default)")
    simplify: bool = param(True, help="shortcut and reduce the path with OMPL's PathSimplifier")
    retract_m: float = param(0.0, ge=0.0, help="first back the tool off the surface by this along its axis, plan "
                                               "between the backed-off configurations, approach at the end [m] "
                                               "(0 = off, the paper; for arms in concave parts: see docs/examples.md)")


def ompl_seed(base: int, call: int) -> int:
    """The OMPL seed of a query: ``derive_seed`` of the config seed and the call seed."""
    return derive_seed(int(base), int(call))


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
    d_self = checker.self_distance(kin.sphere_centers(xi[None]))
    if d_self is not None and float(d_self[0]) <= checker.margin_m:
        return f"{which} configuration in self-collision: sphere gap {float(d_self[0]):.4f} m"
    return f"{which} configuration in collision: d_O = {checker.d_O(xi):.4f} m"


class StatesBudget:
    """Termination test for OMPL: the checker's states since ``start()`` reach ``limit``, or the safety clock fires.

    Called by OMPL (``ob.PlannerTerminationCondition``) once per iteration; never raises
    (an exception inside OMPL's loop would not unwind cleanly): the caller looks at
    ``clock.fired`` afterwards.
    """

    def __init__(self, checker: Any, limit: int, clock: SafetyClock) -> None:
        self.checker, self.limit, self.clock = checker, int(limit), clock
        self.start()

    def start(self) -> None:
        self.states0 = self.checker.states_checked
        self.exhausted = False

    def used(self) -> int:
        return self.checker.states_checked - self.states0

    def __call__(self) -> bool:
        if self.used() >= self.limit:
            self.exhausted = True
            return True
        return self.clock.expired()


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
    def _solve(self, a: np.ndarray, b: np.ndarray, seed: int, simplify: bool,
               clock: SafetyClock) -> tuple[np.ndarray | None, dict]:
        """Seed OMPL's RNGs (quietly) and solve; OMPL's log level is restored afterwards."""
        from ompl import util as ou

        previous = ou.getLogLevel()
        try:
            ou.setLogLevel(ou.LogLevel.LOG_NONE)  # setSeed logs an error after the first RNG; harmless (module doc)
            ou.RNG.setSeed(ompl_seed(self.params.seed, seed))
            ou.setLogLevel(ou.LogLevel.LOG_WARN)
            return self._solve_seeded(a, b, simplify, clock)
        finally:
            ou.setLogLevel(previous)

    def _solve_seeded(self, a: np.ndarray, b: np.ndarray, simplify: bool,
                      clock: SafetyClock) -> tuple[np.ndarray | None, dict]:
        from ompl import base as ob
        from ompl import geometric as og

        ck, n, p = self.checker, self.checker.n, self.params
        stats: dict[str, Any] = {"state_calls": 0, "motion_calls": 0}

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
        budget = StatesBudget(ck, p.max_states_checked, clock)
        t0 = time.perf_counter()
        ss.solve(ob.PlannerTerminationCondition(budget))
        stats["solve_s"] = time.perf_counter() - t0
        stats["solve_states"] = budget.used()
        if clock.fired:
            raise clock.fail(self._query_name(a, b), f"max_states_checked = {p.max_states_checked}, "
                             f"{budget.used()} used", "safety_time_s of the lift-off planner (planner_params)")
        if not ss.haveExactSolutionPath():
            return None, stats
        path = ss.getSolutionPath()
        stats["raw_waypoints"] = int(path.getStateCount())
        if simplify and p.simplify_max_states_checked > 0:
            budget = StatesBudget(ck, p.simplify_max_states_checked, clock)
            t1 = time.perf_counter()
            og.PathSimplifier(si).simplify(path, ob.PlannerTerminationCondition(budget), False)  # budget caps it
            stats["simplify_s"] = time.perf_counter() - t1
            stats["simplify_states"] = budget.used()
            stats["simplify_budget_reached"] = budget.exhausted
            if clock.fired:
                raise clock.fail(self._query_name(a, b) + " (simplification)",
                                 f"simplify_max_states_checked = {p.simplify_max_states_checked}, "
                                 f"{budget.used()} used", "safety_time_s of the lift-off planner (planner_params)")
        Q = np.array([path.getState(i)[0:n] for i in range(path.getStateCount())], dtype=float)
        del mv, ss  # keep the validator alive until OMPL is done with it
        return Q, stats

    def _query_name(self, a: np.ndarray, b: np.ndarray) -> str:
        return (f"lift-off planner {self.name} (seed {self.params.seed}) on the query "
                f"{np.round(a, 4).tolist()} -> {np.round(b, 4).tolist()}")

    # ------------------------------------------------------------------ API
    def plan(self, xi_a: np.ndarray, xi_b: np.ndarray, seed: int = 0) -> LiftoffResult:
        """A collision-free path from ``xi_a`` to ``xi_b``, or a recorded failure.

        With ``retract_m``: the tool first backs off the surface along −σ_t (a configuration
        found by a few damped least-squares steps, same tool orientation), RRT-Connect joins
        the two backed-off configurations, and the tool approaches along σ_t at the end; where
        a back-off cannot be found or its straight segment is not valid, the query plans from
        the contact configuration itself. Raises only ``SafetyTimeExceeded`` (the safety net
        fired: see the module doc)."""
        clock = SafetyClock(self.params.safety_time_s)

        def solve(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray | None, dict]:
            ar, br = (self.backed_off(x) for x in (a, b)) if self.params.retract_m > 0 else (None, None)
            ends = [x if r is None else r for x, r in ((a, ar), (b, br))]
            Q, stats = self._solve(ends[0], ends[1], seed, self.params.simplify, clock)
            stats["retracted"] = int(ar is not None) + int(br is not None)
            if Q is None:
                return None, stats
            parts = ([a[None]] if ar is not None else []) + [Q] + ([b[None]] if br is not None else [])
            return np.concatenate(parts), stats

        return plan_guarded(self, xi_a, xi_b, seed, solve)

    def backed_off(self, xi: np.ndarray) -> np.ndarray | None:
        """ξ with the tool ``retract_m`` back along −σ_t, its orientation kept, and the straight
        segment from ξ valid; None where the steps do not reach it within 0.5 mm."""
        ck, d = self.checker, float(self.params.retract_m)
        kin = ck.kin
        x = np.asarray(xi, float).copy()
        ev = kin.evaluate(x[None])
        target, axis = ev["p_t"][0] - d * ev["n_t"][0], ev["n_t"][0]
        for _ in range(BACKOFF_ITERS):
            ev = kin.evaluate(x[None])
            r = np.r_[ev["p_t"][0] - target, BACKOFF_W_ORIENT * (ev["n_t"][0] - axis)]
            if np.linalg.norm(r[:3]) < 1e-5 and np.linalg.norm(r[3:]) < 1e-5:
                break
            Jp, Jn = kin.tool_jacobians(x[None])
            J = np.vstack([Jp[0], BACKOFF_W_ORIENT * Jn[0]])
            x = np.clip(x - J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), r), self.lower, self.upper)
        ev = kin.evaluate(x[None])
        if np.linalg.norm(ev["p_t"][0] - target) > 5e-4 or not ck.motion_valid(xi, x):
            return None
        return x


def budget_reason(params: Any) -> str:
    """The failure reason of a query whose budget ran out."""
    return f"no path found within the budget of {params.max_states_checked} states checked"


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
            return fail(budget_reason(planner.params), stats)
        Q[0], Q[-1] = a, b  # exact endpoints (OMPL copies them; make it explicit)
        if not ck.path_valid(Q):
            return fail("planner output failed the independent segment re-check", stats)
        secs = time.perf_counter() - t0
        checked = ck.states_checked - checked0
        stats["checks_per_s"] = checked / secs if secs > 0 else 0.0
        return LiftoffResult(True, Q, path_length(Q), secs, "", planner.name, checked, stats)
    except SafetyTimeExceeded:
        raise  # the safety net fails the node: a load-dependent result must not be kept
    except Exception as exc:  # noqa: BLE001 - a planner failure is recorded, never raised
        return fail(f"planner error: {type(exc).__name__}: {exc}")


@register
class OMPLRRTConnect(LiftoffPlanner):
    """RRT-Connect from OMPL (the paper's planner), budgeted, seeded, simplified."""

    name = NAME
    Params = RRTConnectParams
    description = "OMPL RRT-Connect, batched segment checks, simplified"

    def planner(self, checker: Any) -> RRTConnectPlanner:
        return RRTConnectPlanner(self.params, checker)
