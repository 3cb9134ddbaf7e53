"""Lift-off planners (paper III-C c): collision-free C-space paths between two configurations.

A library API used by the connector stages, not a pipeline node::

    from propcover.plugins.liftoff import make_planner, planner_from_config
    planner = make_planner("ompl_rrt_connect", {"max_states_checked": 200_000, "seed": 3}, checker)
    res = planner.plan(xi_a, xi_b, seed=7)      # LiftoffResult; never raises on "no path"
    if res.ok: res.path, res.length             # (K, n) waypoints, ℓ_RRT = Σ‖Δξ‖_A

Planners are registered by name with a params dataclass (``configs/liftoff/<name>.yaml``
holds ``plugin: <name>`` and the params). Every segment of a returned path passed
``checker.motion_valid``; the start and goal are exactly ``xi_a`` and ``xi_b``.

A query is a function of (params, call seed, endpoints): every planner stops on a budget of
states checked by the collision checker (``max_states_checked``), never on the clock, and
seeds its randomness from ``core.seeds.derive_seed`` of its seed param and the call seed.
Its ``safety_time_s`` (not semantic) is a wall-clock safety net: if it fires, ``plan``
raises ``SafetyTimeExceeded`` (the node fails, nothing is cached) instead of returning.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from propcover.core.errors import ConfigError, RegistryError
from propcover.core.params import build_params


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


@dataclass(frozen=True)
class PlannerEntry:
    name: str
    Params: type
    factory: Callable[[Any, Any], Planner]  # (params, checker) -> Planner
    description: str = ""


PLANNERS: dict[str, PlannerEntry] = {}


def register_planner(name: str, params_cls: type, factory: Callable[[Any, Any], Planner],
                     description: str = "") -> None:
    """Add a planner under ``name``; a second, different registration of a name is refused."""
    if not name or not isinstance(name, str):
        raise RegistryError(f"lift-off planner name must be a non-empty string, got {name!r}")
    old = PLANNERS.get(name)
    new = PlannerEntry(name, params_cls, factory, description)
    ident = (getattr(factory, "__module__", ""), getattr(factory, "__qualname__", repr(factory)))
    if old is not None and (getattr(old.factory, "__module__", ""), getattr(old.factory, "__qualname__", "")) != ident:
        raise RegistryError(f"duplicate lift-off planner {name!r}: already registered by "
                            f"{getattr(old.factory, '__module__', '?')}.{getattr(old.factory, '__qualname__', '?')}")
    PLANNERS[name] = new


def planner_names() -> list[str]:
    return sorted(PLANNERS)


def make_planner(name: str, params: dict[str, Any] | None, checker: Any) -> Planner:
    """Build planner ``name`` with a params mapping (checked like any stage's params)."""
    entry = PLANNERS.get(name)
    if entry is None:
        raise RegistryError(f"unknown lift-off planner {name!r}; registered planners: {planner_names()}")
    p = build_params(entry.Params, params or {}, f"liftoff/{name}")
    return entry.factory(p, checker)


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
