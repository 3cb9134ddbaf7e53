"""Surface walks: carry a configuration from one surface point to a neighbour in contact (ours).

Used by the LL island continuation (``build.LLBuilder.island_rounds``, :func:`island_walks`). f_S (eq. 5) seeds the
IK at every interpolated point with the straight interpolation of the *two end
configurations*; when one end must move out of collision (``ik.repair``), those
seeds jump, and so do the solutions. A walk seeds each step with the previous step's
solution instead (a continuation), and repairs every step toward a margin, so the repair
acts a little at every step:

    ξ_0 = ξ_a,  ξ_k = f_IK(‖ξ − ξ_{k−1}‖_A, x_k) (+ repair),  x_k on the surface from x_a to x_b

with the targets x_k the interpolated point-normal pairs moved onto the mesh (as f_S
does), the last one exactly x_b. It holds iff every ξ_k is a valid IK solution and every
consecutive pair satisfies f_lin (eq. 4, with the dense contact and motion checks): the
walk is then a certified contact path from ξ_a to a new configuration at x_b.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.motion.cspace import a_norm
from propcover.motion.families import FamilyTable
from propcover.plugins.ll_graph.pieces import continuation_seeds, outward_seeds

WALK_STEP_M = 0.005  # tool travel per walk step [m]
WALK_CHUNK = 4  # walks per map item: fixed, since a walk's bits depend on the other walks of its chunk


def _step_ik(con: Any, P: np.ndarray, N: np.ndarray, seeds: np.ndarray, tilt: float) -> np.ndarray:
    """f_IK of one walk step: ``con.ik`` with its collision repair, tilted by ``tilt`` where the
    IK is the DLS family's (the projection IK has no tilt: it repairs with the exact axis)."""
    from propcover.motion.connect import FamilyDLS

    if isinstance(con.ik, FamilyDLS):
        return con.ik.solve(P, N, seeds, tilt=tilt)[0]
    return con.ik.solve(P, N, seeds)[0]


def walk_steps(PA: np.ndarray, PB: np.ndarray, step_m: float = WALK_STEP_M) -> int:
    """K of a batch of walks: ceil(max ‖p_b − p_a‖ / step_m), at least 2."""
    PA, PB = np.atleast_2d(PA), np.atleast_2d(PB)
    return max(2, int(np.ceil(np.linalg.norm(PB - PA, axis=1).max() / step_m))) if len(PA) else 2


def surface_walks(con: Any, XA: np.ndarray, PA: np.ndarray, NA: np.ndarray, PB: np.ndarray, NB: np.ndarray,
                  step_m: float = WALK_STEP_M, margin_m: float = 0.02, tilt: float = 0.0, K: int | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ok (B,), paths (B, K+1, n), lengths ‖·‖_A (B,)) of walks from ξ_a at x_a to x_b.

    ``con`` is a ``connector.connect.Connector`` (its ``ik`` with repair for our use);
    K steps for every walk of the batch (default :func:`walk_steps`). Every step's
    solution is repaired to keep its spheres ``margin_m`` from obstacles where it can, so
    the walk bends away from them gradually instead of jumping once it hits one. ``tilt``:
    the repair may tilt the tool axis within |σ_t·n + 1| ≤ tilt (``ik.repair``; it must stay
    below τ_o, which the IK validator and f_lin check at every step).
    """
    XA = np.atleast_2d(np.asarray(XA, float))
    B, n = XA.shape
    if B == 0:
        return np.zeros(0, bool), np.zeros((0, 1, n)), np.zeros(0)
    PA, NA, PB, NB = (np.atleast_2d(np.asarray(v, float)) for v in (PA, NA, PB, NB))
    K = walk_steps(PA, PB, step_m) if K is None else int(K)
    t = np.arange(1, K + 1) / K
    P = PA[:, None] + (PB - PA)[:, None] * t[None, :, None]  # (B, K, 3)
    N = NA[:, None] + (NB - NA)[:, None] * t[None, :, None]
    N /= np.linalg.norm(N, axis=2, keepdims=True)
    if con.surface is not None:
        P[:, :-1], N[:, :-1] = con.project_targets(P[:, :-1], N[:, :-1])
    P[:, -1], N[:, -1] = PB, NB
    path = np.empty((B, K + 1, n))
    path[:, 0] = XA
    ok = np.ones(B, dtype=bool)
    cur = XA.copy()
    from propcover.plugins.ik.problem import OK
    from propcover.plugins.ik.repair import repair

    def sdf(q: np.ndarray) -> np.ndarray:
        return np.asarray(con.checker.sdf(q), float)

    for k in range(K):
        X = _step_ik(con, P[:, k], N[:, k], cur, tilt)
        X = repair(con.kin, sdf, X, P[:, k], N[:, k], margin_m=margin_m, tilt=tilt)  # keep the margin at every step
        ok_k = (con.ik.validator.check(X, P[:, k], N[:, k]).code == OK) & con.checker.valid(X)
        ok &= ok_k
        cur = np.where(ok_k[:, None], X, cur)
        path[:, k + 1] = X
    idx = np.flatnonzero(ok)
    if idx.size:
        Pseq = np.concatenate([PA[idx, None], P[idx]], axis=1)
        Nseq = np.concatenate([NA[idx, None], N[idx]], axis=1)
        Q = path[idx]
        seg = con.f_lin(Q[:, :-1].reshape(-1, n), Q[:, 1:].reshape(-1, n), Pseq[:, :-1].reshape(-1, 3),
                        Nseq[:, :-1].reshape(-1, 3), Pseq[:, 1:].reshape(-1, 3), Nseq[:, 1:].reshape(-1, 3))
        ok[idx] = seg.reshape(idx.size, K).all(axis=1)
    length = np.full(B, np.inf)
    good = np.flatnonzero(ok)
    if good.size:
        length[good] = a_norm(np.diff(path[good], axis=1), con.A).sum(axis=1)
    return ok, path, length


def _walk_chunk(item: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`surface_walks` of one chunk in a worker (its Connector cached per process)."""
    from propcover.motion.connect import ConnectorSettings
    from propcover.motion.parallel import tools

    robot, model, settings, surfaces, XA, PA, NA, PB, NB, K, tilt = item
    con = tools(robot, model, ConnectorSettings(**settings), surfaces)
    return surface_walks(con, XA, PA, NA, PB, NB, tilt=tilt, K=K)


def parallel_walks(ctx: Any, robot: Any, model: Any, settings: Any, surfaces: Any, tilt: float, desc: str
                   ) -> Any:
    """A walker for :func:`island_walks`: :func:`surface_walks` over ``ctx.map`` in chunks of
    ``WALK_CHUNK`` walks, every chunk with the K of the whole batch. The chunk size is fixed,
    not derived from the worker count: a walk's result depends (in its last bits, through
    the batched IK and repair iterations) on the other walks of its chunk, so only a fixed
    chunking keeps the result independent of the workers (docs/stages/ll_graph.md)."""
    from dataclasses import asdict

    from propcover.motion.parallel import chunks

    sd = asdict(settings)

    def walker(XA: np.ndarray, PA: np.ndarray, NA: np.ndarray, PB: np.ndarray, NB: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        K = walk_steps(PA, PB)
        items = [(robot, model, sd, surfaces, XA[a:b], PA[a:b], NA[a:b], PB[a:b], NB[a:b], K, tilt)
                 for a, b in chunks(len(XA), WALK_CHUNK)]
        res = ctx.map(_walk_chunk, items, desc=desc)
        return (np.concatenate([r[0] for r in res]), np.concatenate([r[1] for r in res]),
                np.concatenate([r[2] for r in res]))

    return walker


def island_walks(walker: Any, E: np.ndarray, islands: np.ndarray, node_point: np.ndarray, main: np.ndarray,
                  node_xi: np.ndarray, table: FamilyTable, max_hops: int, outward: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray], np.ndarray, np.ndarray]:
    """(target points, seed nodes, walk ok, walk paths, walk lengths, inward) of one continuation round.

    ``walker(XA, PA, NA, PB, NB) -> (ok, paths, lengths)`` walks a batch (:func:`parallel_walks`,
    or :func:`surface_walks` with its Connector bound).

    Walks start at the main-piece nodes next to each island point; an island point that
    none of them reaches is tried again from the nodes 2, …, ``max_hops`` point edges away
    (a walk across the neighbour's spot can miss the pose where the neighbour's own step
    fails). With ``outward``, an island point that no inward
    walk reaches is walked *out of*: from each of its nodes to each neighbouring main-piece
    point (``inward`` False), where the new node may then join a main node by E/F. A walk is
    not symmetric: its steps are seeded by the last one, so the start decides the branch
    of f_IK (docs/stages/ll_graph.md)."""
    ips, seeds, oks, paths, lens, inward = [], [], [], [], [], []

    def walk(ip: np.ndarray, seed: np.ndarray, into: bool) -> np.ndarray:
        ok, w, length = walker(node_xi[seed], table.points[node_point[seed]], table.normals[node_point[seed]],
                               table.points[ip], table.normals[ip])
        ips.append(ip)
        seeds.append(seed)
        oks.append(ok)
        paths.extend(w)
        lens.append(length)
        inward.append(np.full(len(ip), into))
        return ok

    todo = np.asarray(islands, dtype=np.int64)
    for hops in range(1, max_hops + 1):
        ip, seed = continuation_seeds(E, todo, node_point, main, hops)
        if len(ip):
            ok = walk(ip, seed, True)
            todo = np.setdiff1d(todo, ip[ok])
        if not len(todo):
            break
    if outward and len(todo):
        ip, seed = outward_seeds(E, todo, node_point, main)
        if len(ip):
            walk(ip, seed, False)
    if not ips:
        return (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool), [], np.zeros(0),
                np.zeros(0, bool))
    return (np.concatenate(ips), np.concatenate(seeds), np.concatenate(oks), paths, np.concatenate(lens),
            np.concatenate(inward))
