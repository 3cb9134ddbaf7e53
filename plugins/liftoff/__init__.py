"""Lift-off planners (paper III-C c): collision-free C-space paths between two configurations.

The ``liftoff`` component family (``propcover.core.component``): not a pipeline node but the
part of hl_graph, ll_graph and assembly that plans lift-offs, chosen once by config
(``liftoff=straight_shortcut``, ``liftoff.seed=3``; each of those stages has
``planner: ${liftoff}``) and keyed in each of them::

    from propcover.plugins.liftoff import make_planner
    planner = make_planner("ompl_rrt_connect", {"seed": 3}, checker)   # or spec.build().planner(checker)
    res = planner.plan(xi_a, xi_b, seed=7)      # LiftoffResult; never raises on "no path"
    if res.ok: res.path, res.length             # (K, n) waypoints, ℓ_RRT = Σ‖Δξ‖_A

A planner plugin is a :class:`LiftoffPlanner` subclass registered with ``@register``
(``configs/liftoff/<name>.yaml`` holds ``plugin: <name>`` and its params). Every segment of a
returned path passed ``checker.motion_valid``; the start and goal are exactly ``xi_a`` and
``xi_b``.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from propcover.core.component import Component
from propcover.core.errors import ConfigError
from propcover.core.params import component_spec
from propcover.core.registry import REGISTRY


@dataclass
class LiftoffResult:
    """Outcome of one planning query (a failure is a result too, with its reason)."""

    ok: bool
    path: np.ndarray  # (K, n) waypoints from xi_a to xi_b; (0, n) on failure
    length: float  # Σ ‖ξ_{k+1} − ξ_k‖_A [m | rad]; inf on failure
    seconds: float  # wall time of the query
    reason: str  # "" on success, else why no path was returned
    planner: str = ""
    states_checked: int = 0  # configurations evaluated by the collision checker
    stats: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """JSON-safe summary (without the path)."""
        return {"ok": self.ok, "length": self.length if np.isfinite(self.length) else None,
                "seconds": self.seconds, "reason": self.reason, "planner": self.planner,
                "states_checked": self.states_checked, "waypoints": int(len(self.path)), **self.stats}


class Planner(Protocol):
    name: str

    def plan(self, xi_a: np.ndarray, xi_b: np.ndarray, seed: int) -> LiftoffResult: ...


class LiftoffPlanner(Component):
    """Base of the lift-off planner components: ``planner(checker)`` makes the query object."""

    family = "liftoff"

    def planner(self, checker: Any) -> Planner:
        raise NotImplementedError


def planner_names() -> list[str]:
    """The registered lift-off planners."""
    return sorted(c.name for c in REGISTRY.components() if c.family == LiftoffPlanner.family)


def make_planner(name: str, params: dict[str, Any] | None, checker: Any) -> Planner:
    """Build planner ``name`` with a params mapping (checked like any plugin's params)."""
    spec = component_spec(LiftoffPlanner.family, {"plugin": name, **(params or {})}, f"liftoff/{name}")
    return spec.build().planner(checker)


def planner_from_config(cfg: dict[str, Any], checker: Any) -> Planner:
    """Build a planner from a config mapping ``{plugin: <name>, <params>...}`` (configs/liftoff/*.yaml)."""
    cfg = dict(cfg)
    name = cfg.pop("plugin", None)
    if name is None:
        raise ConfigError(f"lift-off config needs 'plugin: <name>' (one of {planner_names()}), got keys {sorted(cfg)}")
    return make_planner(str(name), cfg, checker)


def path_length(path: np.ndarray, A: np.ndarray | None = None) -> float:
    """Σ ‖ξ_{k+1} − ξ_k‖_A of a waypoint path (A = I when None)."""
    P = np.asarray(path, float)
    if len(P) < 2:
        return 0.0
    D = np.diff(P, axis=0)
    if A is None:
        return float(np.linalg.norm(D, axis=1).sum())
    return float(np.sqrt(np.einsum("ki,ij,kj->k", D, np.asarray(A, float), D)).sum())


from propcover.plugins.liftoff import ompl_rrt_connect as _ompl  # noqa: E402,F401  (registers)
from propcover.plugins.liftoff import straight_shortcut as _straight  # noqa: E402,F401  (registers)
