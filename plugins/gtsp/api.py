"""One entry point for all GTSP backends: ``solve(instance, backend, **opts) -> GTSPTour``."""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

from propcover.core.errors import ConfigError
from propcover.plugins.gtsp.artifacts import GTSPInstance, GTSPTour
from propcover.plugins.gtsp.common import closed_form, finish, to_instance_order
from propcover.plugins.gtsp.glns import GLNSOptions, construct, solve_glns
from propcover.plugins.gtsp.noon_bean import LKHOptions, solve_noon_bean

BACKENDS: dict[str, type] = {"lkh_noon_bean": LKHOptions, "glns": GLNSOptions}


@dataclass
class SolveResult:
    """A tour plus what is not part of the (deterministic) artifact: wall time and solver stats."""

    tour: GTSPTour
    seconds: float
    stats: dict[str, Any] = field(default_factory=dict)


def make_options(backend: str, opts: dict[str, Any]) -> Any:
    """The backend's options dataclass from keyword options; unknown names are a ConfigError."""
    if backend not in BACKENDS:
        raise ConfigError(f"unknown GTSP backend {backend!r}; known: {sorted(BACKENDS)}")
    cls = BACKENDS[backend]
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(opts) - names)
    if unknown:
        raise ConfigError(f"GTSP backend {backend}: unknown option(s) {unknown}; known: {sorted(names)}")
    return cls(**opts)


def solve_with_stats(instance: GTSPInstance, backend: str = "lkh_noon_bean", **opts: Any) -> SolveResult:
    """Solve ``instance`` with ``backend``; the tour is verified independently before it is returned."""
    o = make_options(backend, opts)
    t0 = time.perf_counter()
    cf = closed_form(instance)
    if backend == "glns":
        nodes, st = solve_glns(cf, o)
    else:
        ub = construct(cf, seed=o.seed)
        nodes, st = solve_noon_bean(cf, o, ub)
    tour = finish(instance, to_instance_order(cf, nodes), backend)
    return SolveResult(tour=tour, seconds=time.perf_counter() - t0, stats=dataclasses.asdict(st))


def solve(instance: GTSPInstance, backend: str = "lkh_noon_bean", **opts: Any) -> GTSPTour:
    """Best tour found by ``backend`` ("lkh_noon_bean" or "glns"); options as in LKHOptions / GLNSOptions."""
    return solve_with_stats(instance, backend, **opts).tour
