"""Connection checks and lift-off planner calls spread over ``ctx.map``.

Work is cut into chunks of a *fixed* size (independent of the worker count) and every
chunk is a pure function of its arguments, so results are identical for any number of
workers. Every planner call carries its own seed, ``pair_seed`` of the stage's seed param,
the ids of its two configurations (points or clusters of the stage's inputs) and the
attempt number, and stops on the planner's budget of states checked (``liftoff``): which
worker runs it, in which order, and how busy the machine is change nothing.

Module-level functions with picklable arguments (robot spec, collision model, plain
arrays) as the process pool requires; each worker process builds its kinematics and
checker once per (robot, model) and keeps them in a small cache.
"""
from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from propcover.core.seeds import derive_seed
from propcover.motion.connect import Connector, ConnectorSettings

_CACHE: dict[tuple, Any] = {}
CHUNK_PAIRS = 512  # connection checks per map item
CHUNK_PLANS = 4  # planner calls per map item


def _key(robot: Any, model: Any) -> tuple:
    from propcover.core.artifacts import content_digest

    return (content_digest(robot), content_digest(model))


def surface_distance(surfaces: Any, crease_angle_deg: float) -> Any:
    """``contact.surface.SurfaceDistance`` of a SurfaceSet (the verifier's contact geometry), cached per process."""
    from propcover.core.artifacts import content_digest
    from propcover.contact.surface import SurfaceDistance

    key = ("surface", content_digest(surfaces), float(crease_angle_deg))
    sd = _CACHE.get(key)
    if sd is None:
        sd = SurfaceDistance(surfaces, crease_angle_deg=crease_angle_deg)
        _CACHE[key] = sd
    return sd


def tools(robot: Any, model: Any, settings: ConnectorSettings | None = None, surfaces: Any = None) -> Connector:
    """A Connector (kinematics + checker + IK projection) for (robot, model), cached per process.

    With ``surfaces`` (a SurfaceSet) its dense contact check also measures against the meshes."""
    from propcover.plugins.collision.checker import CollisionChecker
    from propcover.plugins.robot.kinematics import Kinematics

    rk = id(robot), id(model)
    base = _CACHE.get(rk)
    if base is None or base[0] is not robot or base[1] is not model:
        key = _key(robot, model)
        base = _CACHE.get(key)
        if base is None:
            kin = Kinematics(robot)
            base = (robot, model, kin, CollisionChecker(model, robot, kinematics=kin))
            if len(_CACHE) > 8:
                _CACHE.clear()
            _CACHE[key] = base
        _CACHE[rk] = base
    _, _, kin, checker = base
    settings = settings or ConnectorSettings()
    surface = None if surfaces is None else surface_distance(surfaces, settings.crease_angle_deg)
    return Connector(kin, checker, settings, surface=surface)


def chunks(n: int, size: int) -> list[tuple[int, int]]:
    """[(start, stop)] covering range(n) in pieces of ``size``."""
    return [(s, min(n, s + size)) for s in range(0, n, size)]


# --------------------------------------------------------------------------- connections
def _connect_chunk(item: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lin_ok, s_ok, s_len, s_path) for one chunk of pairs; f_S only where f_lin fails."""
    robot, model, settings_dict, XA, XB, PA, NA, PB, NB, want_s, surfaces = item
    con = tools(robot, model, ConnectorSettings(**settings_dict), surfaces)
    lin = con.f_lin(XA, XB, PA, NA, PB, NB)
    B, n = XA.shape
    T = con.settings.n_lin
    s_ok = np.zeros(B, dtype=bool)
    s_len = np.full(B, np.inf)
    s_path = np.zeros((B, T + 2, n))
    todo = np.flatnonzero(~lin & want_s)
    if todo.size:
        r = con.f_S(XA[todo], XB[todo], PA[todo], NA[todo], PB[todo], NB[todo])
        s_ok[todo], s_len[todo], s_path[todo] = r.ok, r.length, r.path
    return lin, s_ok, s_len, s_path, np.array(con.checker.states_checked)


def connect_pairs(ctx: Any, robot: Any, model: Any, settings: ConnectorSettings, XA: np.ndarray, XB: np.ndarray,
                  PA: np.ndarray, NA: np.ndarray, PB: np.ndarray, NB: np.ndarray,
                  want_s: np.ndarray | None = None, desc: str = "connections",
                  surfaces: Any = None) -> dict[str, np.ndarray]:
    """f_lin for every pair and f_S where f_lin fails (and ``want_s``), over ``ctx.map``.

    ``surfaces`` (a SurfaceSet, optional): the dense contact check also measures the tool
    against the surface meshes, as the verifier does (``Connector.contact_valid``).

    Returns lin (B,), s_ok (B,), s_len (B,), s_path (B, N_lin+2, n).
    """
    B = len(XA)
    n = XA.shape[1] if XA.ndim == 2 else 0
    T = settings.n_lin
    if B == 0:
        return {"lin": np.zeros(0, bool), "s_ok": np.zeros(0, bool), "s_len": np.zeros(0),
                "s_path": np.zeros((0, T + 2, n))}
    ws = np.ones(B, dtype=bool) if want_s is None else np.asarray(want_s, dtype=bool)
    sd = asdict(settings)
    items = [(robot, model, sd, XA[a:b], XB[a:b], PA[a:b], NA[a:b], PB[a:b], NB[a:b], ws[a:b], surfaces)
             for a, b in chunks(B, CHUNK_PAIRS)]
    res = ctx.map(_connect_chunk, items, desc=desc)
    return {"lin": np.concatenate([r[0] for r in res]), "s_ok": np.concatenate([r[1] for r in res]),
            "s_len": np.concatenate([r[2] for r in res]), "s_path": np.concatenate([r[3] for r in res])}


# --------------------------------------------------------------------------- lift-off planner
def plan_chunk(item: tuple) -> list[tuple[bool, np.ndarray, float, str]]:
    """Run the lift-off planner on a chunk of (ξ_a, ξ_b, seed) -> [(ok, path, length, reason)]."""
    robot, model, planner_spec, jobs = item
    con = tools(robot, model)
    planner = planner_spec.build().planner(con.checker)
    out = []
    for xa, xb, seed in jobs:
        r = planner.plan(np.asarray(xa, float), np.asarray(xb, float), int(seed))
        path = np.array(r.path, dtype=np.float64) if r.ok and r.path is not None else np.zeros((0, len(xa)))
        if len(path) >= 2:
            path[0], path[-1] = xa, xb  # exact endpoints, so pieces join without a gap
        out.append((bool(r.ok), path, float(r.length) if r.ok else float("inf"), str(r.reason or "")))
    return out


def plan_liftoffs(ctx: Any, robot: Any, model: Any, planner: Any, XA: np.ndarray, XB: np.ndarray, seeds: np.ndarray, desc: str = "lift-off paths",
                  A: np.ndarray | None = None, chunk: int = CHUNK_PLANS) -> list[tuple[bool, np.ndarray, float, str]]:
    """RRT-Connect (or the configured planner) for every (XA[k], XB[k]) with its own seed.

    Returns (ok, path, ℓ, reason) per pair; ℓ is recomputed as Σ‖Δξ‖_A when ``A`` is given.
    ``chunk``: calls per map item (each call has its own seed, so it changes no result; the
    lazy rounds plan a few calls at a time and use 1 to keep every worker busy).
    """
    jobs = [(XA[k], XB[k], int(seeds[k])) for k in range(len(XA))]
    items = [(robot, model, planner, jobs[a:b]) for a, b in chunks(len(jobs), chunk)]
    res = ctx.map(plan_chunk, items, desc=desc)
    out = [r for chunk in res for r in chunk]
    if A is not None:
        from propcover.motion.cspace import path_length

        out = [(ok, q, path_length(q, A) if ok else float("inf"), why) for ok, q, _, why in out]
    return out


def plan_liftoffs_retrying(ctx: Any, robot: Any, model: Any, planner: Any, XA: np.ndarray, XB: np.ndarray, ids_a: np.ndarray, ids_b: np.ndarray, seed: int,
                           retries: int, desc: str, A: np.ndarray | None = None, chunk: int = CHUNK_PLANS
                           ) -> tuple[list[tuple[bool, np.ndarray, float, str]], dict]:
    """``plan_liftoffs`` for every pair, then again for the calls that failed, up to ``retries``
    times: attempt k seeds pair (i, j) with ``pair_seed(seed, ids_a[i], ids_b[j], k)`` (a query
    whose budget ran out may succeed from another seed). The number of attempts, like each
    call's budget, is a count, so the result does not depend on timing. Returns the last
    result per pair and {"first_failures": failed first calls, "reasons": every failure reason seen}."""
    out: list = [None] * len(XA)
    todo = list(range(len(XA)))
    reasons: set[str] = set()
    first_failures = 0
    for attempt in range(retries + 1):
        if not todo:
            break
        seeds = np.array([pair_seed(seed, int(ids_a[i]), int(ids_b[i]), attempt) for i in todo],
                         dtype=np.int64)
        res = plan_liftoffs(ctx, robot, model, planner, XA[todo], XB[todo], seeds,
                            desc=desc if attempt == 0 else f"{desc}, retry {attempt}", A=A, chunk=chunk)
        for i, r in zip(todo, res):
            out[i] = r
        todo = [i for i in todo if not (out[i][0] and len(out[i][1]) >= 2)]
        reasons |= {out[i][3] for i in todo}
        if attempt == 0:
            first_failures = len(todo)
    return out, {"first_failures": first_failures, "reasons": reasons}


def pair_seed(seed: int, a: int, b: int, attempt: int = 0, step: str = "liftoff") -> int:
    """The seed of a planner call between configurations ``a`` and ``b`` (ids from the stage's
    inputs): ``derive_seed`` of the stage seed, the unordered pair, the step and the attempt.
    Order-free and worker-free."""
    lo, hi = (a, b) if a <= b else (b, a)
    return derive_seed(int(seed), step, int(lo), int(hi), int(attempt))
