"""Collision repair of IK solutions in the null space of the tool task (ours, beyond eq. 2).

f_IK(‖ξ − ξ_seed‖_A, x) stays close to its seed and knows nothing of obstacles, so a
seed from a neighbouring point can give a solution whose vehicle sits inside the hub or
a neighbouring blade while the tool pose itself is fine (at the blade roots of our
scenes; docs/stages/ik.md). The UVMS has n = 10 DOF for a 5-D task (tool position
and axis; the disk's spin is free), so the solution can move in the task's null space.

``repair`` pushes every sphere with d_s < ``margin_m`` outward along the SDF gradient,
through the sphere Jacobians, projected on the null space of the task Jacobian; then a
Gauss-Newton step puts the tool back on (p, n). It returns the repaired ξ; validity is
decided by the caller (``IKValidator`` and the collision checker), as for any IK result.

With ``tilt`` > 0 the tool axis may leave −n inside the cone |σ_t·n + 1| ≤ tilt (eq. 2c
allows τ_o): the null space is then that of the 3-D position task alone, and the steps
back onto the task aim σ_t at the nearest axis inside the cone. The links next to the
tool (the wrist) are fixed by (p, n) exactly; only a tilt moves them away from the hub
at the blade roots. The tool's own spheres (its disk behind the contact face) are fixed
by (p, n) too, so without a tilt they are left out; with one, they are pushed toward
``tool_margin_m`` only (in contact the disk sits a few millimetres off the blade by
design; a larger margin would tilt every contact away from its surface): that is what
lifts the disk's rim off the hub where it would touch it.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.plugins.ik.problem import tangent_basis
from propcover.plugins.robot.kinematics import cross3


def _sphere_jacobians(kin: Any, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centres (B,S,3), J (B,S,3,n)): ∂c_s/∂ξ of every collision sphere centre."""
    jp = kin.joint_poses(X)
    B = X.shape[0]
    C = np.empty((B, kin.n_spheres, 3))
    J = np.empty((B, kin.n_spheres, 3, kin.n))
    for fid, idx, hom in kin._sphere_groups:
        R, p = kin._frame(jp, fid)
        world = np.einsum("bij,js->bsi", R, hom[:3]) + p[:, None, :]  # (B, s, 3)
        Jl, Ja, _ = kin._jacobian(X, jp, fid)
        r = world - p[:, None, :]
        # J_point = J_lin + J_ang × r  (column-wise cross product)
        Jpt = Jl[:, None] + cross3(Ja[:, None], r[:, :, :, None], axis=2)  # (B, s, 3, n)
        C[:, idx] = world
        J[:, idx] = Jpt
    return C, J


def _pinned_spheres(kin: Any) -> np.ndarray:
    """Spheres (S,) bool on the link that carries the tool frame: the task fixes them."""
    ch = kin.chain
    joint = int(ch.frame_joint[kin.tool_id])
    pinned = np.zeros(kin.n_spheres, dtype=bool)
    for fid, idx, _ in kin._sphere_groups:
        if int(ch.frame_joint[fid]) == joint:
            pinned[idx] = True
    return pinned


def _task(kin: Any, X: np.ndarray, P: np.ndarray, T1: np.ndarray, T2: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    """(F (B,5), J (B,5,n)): tool position error and tangent components of σ_t."""
    ev = kin.evaluate(X)
    Jp, Jn = kin.tool_jacobians(X)
    F = np.concatenate([ev["p_t"] - P, np.einsum("bi,bi->b", T1, ev["n_t"])[:, None],
                        np.einsum("bi,bi->b", T2, ev["n_t"])[:, None]], axis=1)
    J = np.concatenate([Jp, np.einsum("bi,bin->bn", T1, Jn)[:, None], np.einsum("bi,bin->bn", T2, Jn)[:, None]],
                       axis=1)
    return F, J


def cone_axis(kin: Any, X: np.ndarray, N: np.ndarray, tilt: float) -> np.ndarray:
    """The unit axis (B,3) nearest to −σ_t(ξ) inside the cone {m : m·n ≥ 1 − tilt} around n."""
    s = -kin.evaluate(X)["n_t"]
    N = N / np.linalg.norm(N, axis=1, keepdims=True)
    cmax = 1.0 - tilt
    cos = np.einsum("bi,bi->b", s, N)
    out = s.copy()
    bad = cos < cmax
    if bad.any():
        perp = s[bad] - cos[bad, None] * N[bad]
        norm = np.linalg.norm(perp, axis=1, keepdims=True)
        perp = np.where(norm > 1e-12, perp / np.maximum(norm, 1e-12), 0.0)
        out[bad] = cmax * N[bad] + np.sqrt(max(0.0, 1.0 - cmax**2)) * perp
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _damped_pinv(Jt: np.ndarray, damping: float) -> np.ndarray:
    """Jᵀ(JJᵀ + λI)⁻¹ of a batch of task Jacobians (b,5,n) -> (b,n,5)."""
    return Jt.transpose(0, 2, 1) @ np.linalg.inv(Jt @ Jt.transpose(0, 2, 1) + damping * np.eye(Jt.shape[1]))


def _task_step(kin: Any, X: np.ndarray, P: np.ndarray, N: np.ndarray, damping: float, tilt: float = 0.0
               ) -> np.ndarray:
    """One damped Gauss-Newton step of ξ (b,n) toward k_t = p, σ_t = −n (or into the tilt cone); unclipped."""
    T1, T2 = tangent_basis(cone_axis(kin, X, N, tilt) if tilt > 0 else N)
    F, Jt = _task(kin, X, P, T1, T2)
    return X - np.einsum("bnk,bk->bn", _damped_pinv(Jt, damping), F)


def repair(kin: Any, sdf: Any, X: np.ndarray, P: np.ndarray, N: np.ndarray, margin_m: float = 0.02,
           iters: int = 150, step: float = 1.0, max_step: float = 0.05, damping: float = 1e-4,
           polish: int = 10, tilt: float = 0.0, tool_margin_m: float = 0.003, stall_iters: int = 10,
           stall_tol_m: float = 1e-4) -> np.ndarray:
    """Push ξ (B,n) out of collision keeping k_t = p, σ_t = −n; ``sdf(points (M,3)) -> (M,)`` [m].

    ``step`` scales the null-space move per iteration (times the deepest shortfall),
    ``max_step`` bounds it [m or rad per DOF]; ``polish`` Gauss-Newton steps end it. Rows
    already clear by ``margin_m`` are left as they are; a row whose deepest shortfall has
    not shrunk by ``stall_tol_m`` in ``stall_iters`` iterations stops (its margin is out of
    reach: a quarter of the island walks' repairs ran all ``iters`` for nothing). Every row
    is computed on its own, so a row's result does not depend on the batch. ``tilt``,
    ``tool_margin_m``: see the module doc.
    """
    X = np.array(X, dtype=np.float64)
    if len(X) == 0:
        return X
    X0 = X.copy()
    P = np.asarray(P, float)
    N = np.asarray(N, float)
    T1, T2 = tangent_basis(N)
    lo, hi = kin.lower, kin.upper
    radii = np.asarray(kin.sphere_radius, float)
    pinned = _pinned_spheres(kin)
    target = np.where(pinned, tool_margin_m, margin_m) if tilt > 0 else np.full(len(pinned), margin_m)
    h = 1e-3
    E = np.eye(3) * h
    live = np.ones(len(X), dtype=bool)  # rows still being repaired
    best = np.full(len(X), np.inf)  # deepest shortfall at the last real improvement [m]
    since = np.zeros(len(X), dtype=np.int64)  # iterations since then
    for _ in range(iters):
        idx = np.flatnonzero(live)
        if not len(idx):
            break
        C, Js = _sphere_jacobians(kin, X[idx])
        B, S = C.shape[:2]
        d = sdf(C.reshape(-1, 3)).reshape(B, S) - radii
        short = np.clip(target - d, 0.0, None)  # (B,S) how far each sphere is from its margin
        if tilt == 0:
            short[:, pinned] = 0.0  # the task fixes the tool's own spheres: nothing can move them
        worst = short.max(axis=1)
        better = worst < best[idx] - stall_tol_m
        best[idx[better]] = worst[better]
        since[idx] = np.where(better, 0, since[idx] + 1)
        stop = (worst <= 0) | (since[idx] >= stall_iters)
        live[idx[stop]] = False
        keep = ~stop
        idx, C, Js, short = idx[keep], C[keep], Js[keep], short[keep]
        if not len(idx):
            break
        rows = idx
        c = C
        grad = np.stack([(sdf((c + E[k]).reshape(-1, 3)) - sdf((c - E[k]).reshape(-1, 3))).reshape(len(rows), S)
                         / (2 * h) for k in range(3)], axis=-1)  # (b,S,3) ∇f_SDF
        g = np.einsum("bs,bsi,bsin->bn", short, grad, Js)  # ascent direction of Σ short·d
        if tilt > 0:  # the axis may tilt: keep only the tool position fixed
            Jt = kin.tool_jacobians(X[rows])[0]
        else:
            _, Jt = _task(kin, X[rows], P[rows], T1[rows], T2[rows])
        pinv = _damped_pinv(Jt, damping)  # (b,n,5) or (b,n,3)
        g_null = g - np.einsum("bnk,bk->bn", pinv, np.einsum("bkn,bn->bk", Jt, g))
        scale = step * short.max(axis=1) / np.maximum(np.linalg.norm(g_null, axis=1), 1e-12)
        dx = g_null * scale[:, None]
        dx = np.clip(dx, -max_step, max_step)
        Xr = X[rows] + dx
        for _gn in range(3):  # back onto the task
            Xr = _task_step(kin, Xr, P[rows], N[rows], damping, tilt)
        X[rows] = np.clip(Xr, lo, hi)
    moved = np.flatnonzero(np.any(X != X0, axis=1))
    if len(moved):
        Xm = X[moved]
        for _ in range(polish):
            Xm = np.clip(_task_step(kin, Xm, P[moved], N[moved], damping, tilt), lo, hi)
        X[moved] = Xm
    return X
