"""Stages ``gtsp/lkh_noon_bean``, ``gtsp/glns`` and ``gtsp/windowed``: instance → tour, backend chosen by config.

Both take ``instance: GTSPInstance`` and give ``tour: GTSPTour``. Wall time and solver
statistics go to ``ctx.note`` (not into the artifact, which must be deterministic). Counts
decide when a search stops (LKH: runs × max_trials; GLNS: max_iterations and
stall_iterations), with seeds from the params, so a tour is a function of the instance and
the params. ``safety_time_s`` is a safety net, not part of the cache key: if it fires, the
node fails (``SafetyTimeExceeded``) and nothing is cached.
"""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from propcover.core.errors import ConfigError
from propcover.core.params import component, param
from propcover.core.registry import register
from propcover.core.stage import Stage, StageContext
from propcover.plugins.gtsp.artifacts import GTSPInstance, GTSPTour
from propcover.plugins.gtsp.api import solve_with_stats


@dataclass
class LKHNoonBeanParams:
    """LKH-3 on the Noon–Bean ATSP of the GTSP: restarts, trial budget, seed, integer scaling."""

    runs: int = param(3, ge=1, help="LKH RUNS (independent restarts; one run misses tours with fewer lift-offs)")
    max_trials: int = param(0, ge=0, help="LKH MAX_TRIALS per run; 0 = max(number of ATSP nodes (LKH default), 100)")
    seed: int = param(1, ge=0, help="LKH SEED (also seeds the upper-bound tour)")
    safety_time_s: float | None = param(None, semantic=False,
                                        help="safety net [s of CPU per LKH pass]: reaching it fails the node; "
                                             "runs × max_trials decide the tour; null = none")
    max_candidates: int = param(10, ge=2, help="LKH MAX_CANDIDATES (5 left tiny Noon–Bean instances suboptimal)")
    precision: int = param(100, ge=1, help="LKH PRECISION; weights must stay below INT_MAX/(2·PRECISION)")
    initial_period: int = param(0, ge=0, help="LKH INITIAL_PERIOD of the ascent; 0 = LKH default")
    compress_tiers: bool = param(True, help="shrink the gaps between cost tiers before integer scaling")
    polish: bool = param(True, help="exact node DP + move-opt on the float costs after LKH")
    rebound: int = param(1, ge=0, help="further LKH passes with the best tour so far as the upper bound, each "
                                       "while it makes the integer scale ≥ 2× finer (0 = one pass)")
    initial_tour: bool = param(False, help="start every LKH pass from its upper-bound tour (INITIAL_TOUR_FILE, "
                                           "run in a child process); set by tour_gtsp=lkh_warm (#22)")

    def validate(self, where: str) -> None:
        from propcover.core.errors import ConfigError

        if self.safety_time_s is not None and self.safety_time_s <= 0:
            raise ConfigError(f"{where}.safety_time_s = {self.safety_time_s} must be > 0 (or null for none)")


@dataclass
class GLNSParams:
    """GLNS-style large neighbourhood search: seed, iteration budgets, annealing, removals."""

    seed: int = param(0, ge=0, help="RNG seed")
    max_iterations: int = param(0, ge=0, help="iteration bound; 0 = 400 · number of sets")
    stall_iterations: int = param(0, ge=0, help="stop after this many iterations without a new best; "
                                                "0 = max(100 · number of sets, 6 trials)")
    safety_time_s: float | None = param(1800.0, semantic=False,
                                        help="wall-clock safety net [s]: reaching it fails the node; the "
                                             "iteration budgets decide the tour; null = none")
    max_removal_fraction: float = param(0.3, gt=0.0, le=1.0, help="largest share of sets removed per iteration")
    max_removals: int = param(50, ge=1, help="largest number of sets removed per iteration")
    trial_iterations_per_set: int = param(30, ge=1, help="a trial anneals over this many iterations per set "
                                                         "(at least 150); then cold/warm restart")
    temperature_start: float = param(0.15, gt=0.0, help="annealing temperature at a trial's start, in units "
                                                        "of the tour's average edge cost")
    temperature_end: float = param(1e-4, gt=0.0, help="annealing temperature at a trial's end (same units)")
    local_search_gap: float = param(0.05, ge=0.0, help="move-opt on trials within this relative gap of the best")
    segment_iterations: int = param(100, ge=1, help="iterations between adaptive-weight updates")
    reaction: float = param(0.2, gt=0.0, le=1.0, help="adaptive-weight reaction factor")
    noise: float = param(0.5, ge=0.0, help="insertion noise amplitude / median edge cost")

    def validate(self, where: str) -> None:
        from propcover.core.errors import ConfigError

        if self.safety_time_s is not None and self.safety_time_s <= 0:
            raise ConfigError(f"{where}.safety_time_s = {self.safety_time_s} must be > 0 (or null for none)")
        if self.temperature_end > self.temperature_start:
            raise ConfigError(f"{where}: temperature_end = {self.temperature_end} exceeds "
                              f"temperature_start = {self.temperature_start}")


class _GTSPStage(Stage):
    """A GTSP backend as a node (instance → tour) and as a component of the stages that solve
    GTSPs inside them (``solver: ${gtsp}`` of hl_graph's, ``${tour_gtsp}`` of ll_graph's lazy lift-off
    loop)."""

    family = "gtsp"
    inputs = {"instance": GTSPInstance}
    outputs = {"tour": GTSPTour}
    usable_as_component = True  # core.params.component("gtsp", ...) may name it

    def solve(self, inst: GTSPInstance, ctx: StageContext) -> tuple[GTSPTour, str]:
        """(tour, what to tell the user): the tour is an item of the run's cache keyed by the
        instance's content, this backend's code and its semantic params, so the node that
        solves an instance a stage already solved with the same solver reuses that tour."""
        from propcover.core.params import semantic_params

        said: list[str] = []

        def compute() -> dict[str, Any]:
            tour, msg = self.compute(inst, ctx)
            said.append(msg)
            return {"tour": tour}

        out, hit = ctx.item(f"gtsp/{self.name}", type(self), semantic_params(self.params), {"instance": inst},
                            compute)
        tour: GTSPTour = out["tour"]
        if hit:
            said.append(f"{inst.n_sets} sets / {inst.n_nodes} nodes: cost {tour.cost:.6g}; the same instance was "
                        "already solved with these params (the lazy lift-off loop's last round): tour reused")
        return tour, said[0]

    def compute(self, inst: GTSPInstance, ctx: StageContext) -> tuple[GTSPTour, str]:
        """Solve (no cache): the tour and one line on how."""
        res = solve_with_stats(inst, self.name, **dataclasses.asdict(self.params))
        return res.tour, _summary(inst, res)

    def quick(self) -> "_GTSPStage":
        """A cheaper solver of the same backend for the lazy loop's rounds in between (the
        loop's last solve is always this one): here the same; LKH overrides it."""
        return self

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        tour, msg = self.solve(inputs["instance"], ctx)
        ctx.note(msg)
        return {"tour": tour}

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        t: GTSPTour = outputs["tour"]
        p = Path(folder) / "gtsp" / f"{t.instance or 'gtsp'}_tour.json"  # next to the instance's .gtsp file
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"backend": t.backend, "cost": t.cost, "open_path": t.open_path,
                                 "instance": t.instance, "nodes": t.nodes.tolist()}, indent=1))
        return [p]


def _summary(inst: GTSPInstance, res: Any) -> str:
    """One line on a solve: size, cost, seconds, how LKH's passes resolved the costs."""
    msg = f"{inst.n_sets} sets / {inst.n_nodes} nodes: cost {res.tour.cost:.6g} in {res.seconds:.2f} s"
    if res.stats.get("stopped_by"):
        msg += f" (stopped by {res.stats['stopped_by']})"
    if res.stats.get("repaired"):
        msg += " (LKH tour was not cluster-contiguous: repaired)"
    passes = res.stats.get("passes") or []
    if passes:  # the integer resolution of each LKH pass (see noon_bean's re-bounding)
        msg += ("; LKH pass resolution " + " → ".join(f"{q['resolution']:.3g}" for q in passes)
                + " cost units per integer step")
    return msg


@register
class LKHNoonBean(_GTSPStage):
    name = "lkh_noon_bean"
    description = "Noon–Bean GTSP→ATSP transformation solved by LKH-3 (elkai)"
    Params = LKHNoonBeanParams

    def quick(self) -> "LKHNoonBean":
        """One LKH run of at most 30 trials, no re-bounding pass: on the Test 2 instances (HL
        342 nodes, LL 426) 0.45 s instead of 2.5 s and 2.7 s instead of 82 s, with the lift-offs
        of the full solve (the cost tiers decide them)."""
        p = self.params
        trials = min(p.max_trials, 30) if p.max_trials else 30
        return LKHNoonBean(dataclasses.replace(p, runs=1, rebound=0, max_trials=trials))


@register
class GLNS(_GTSPStage):
    name = "glns"
    description = "GLNS-style adaptive large neighbourhood search with exact node re-optimisation"
    Params = GLNSParams


@dataclass
class WindowedParams:
    """Windows along a coarse tour (plugins/gtsp/windowed.py): their size, the seam pass, the inner backend."""

    window_sets: int = param(100, ge=2, help="most sets per window: a piece of the coarse tour solved as one "
                                             "GTSP; an instance of no more sets, or without set_group, is "
                                             "solved whole by inner")
    seam_sets: int = param(10, ge=0, help="sets on each side of a window boundary solved again between their "
                                          "fixed neighbours, kept when cheaper (0 = no seam pass)")
    inner: Any = component("gtsp", "lkh_noon_bean", group="window_gtsp",
                           help="the backend of the coarse tour, the windows and the seams (config: "
                                "${window_gtsp}: window_gtsp=glns for GLNS)")

    def validate(self, where: str) -> None:
        if self.inner.plugin == "windowed":
            raise ConfigError(f"{where}.inner.plugin = windowed: the inner backend must solve a window whole "
                              "(lkh_noon_bean or glns)")


@register
class Windowed(_GTSPStage):
    """A large GTSP in windows of consecutive clusters, entries and exits fixed by a coarse tour (#23)."""

    name = "windowed"
    description = "coarse tour over cluster representatives and lift-off ends, then windows along it in parallel"
    Params = WindowedParams

    def compute(self, inst: GTSPInstance, ctx: StageContext) -> tuple[GTSPTour, str]:
        from propcover.plugins.gtsp.common import finish
        from propcover.plugins.gtsp.windowed import backend_options, solve_windowed

        p = self.params
        backend, opts = backend_options(p.inner.build())
        t0 = time.perf_counter()
        nodes, st = solve_windowed(inst, backend, opts, p.window_sets, p.seam_sets, ctx.map)
        tour = finish(inst, nodes, f"windowed/{backend}")
        return tour, (f"{inst.n_sets} sets / {inst.n_nodes} nodes: cost {tour.cost:.6g} in "
                      f"{time.perf_counter() - t0:.2f} s; {st.text()}")

    def quick(self) -> "Windowed":
        """The same windows, each solved by the inner backend's quick solver."""
        from propcover.core.component import ComponentSpec

        q = self.params.inner.build().quick()
        return Windowed(dataclasses.replace(self.params, inner=ComponentSpec("gtsp", q.name, q.params)))
