"""The IK problem of eq. (2): targets, vehicle seeds, the validity test, near-duplicates.

Everything a solver needs besides the optimiser itself, shared by both ik plugins so
that they are judged by exactly the same checks (:class:`IKValidator`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.plugins.collision.checker import CollisionChecker
from propcover.plugins.collision.geometry import nogo_signed_distance
from propcover.plugins.ik.artifacts import CLEARANCE, COLLISION, NO_GO, NO_IK, OK
from propcover.plugins.robot.chain import REVOLUTE
from propcover.plugins.robot.kinematics import Kinematics, cross3

LIMIT_TOL = 1e-9  # slack on ξ_min ≤ ξ ≤ ξ_max (solutions are clipped to the box)
CLEARANCE_TOL = 1e-9  # slack on (2e)


def tangent_basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (B,3) spanning the plane ⊥ n (B,3), continuous away from n ∥ e_x."""
    n = np.atleast_2d(n)
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t1 = cross3(n, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = cross3(n, t1)
    return t1, t2


def angular_dofs(kin: Kinematics) -> np.ndarray:
    """Mask (n,) of the DOFs that are angles (roll, pitch, yaw, revolute joints)."""
    ch = kin.chain
    mask = np.zeros(kin.n, dtype=bool)
    if ch.floating_base:
        mask[3:6] = True
    for j in range(1, len(ch.parent)):
        mask[ch.xi_index[j]] = ch.kind[j] == REVOLUTE
    return mask


def state_distance(kin: Kinematics, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """∞-norm of ξ_a − ξ_b with angles wrapped to (−π, π]: metres and radians mixed.

    Two configurations closer than the duplicate threshold in this metric put every
    part of the robot within a few centimetres of each other (joint angles wrap because
    ξ and ξ + 2π are the same physical state).
    """
    d = np.asarray(a, float) - np.asarray(b, float)
    ang = angular_dofs(kin)
    d[..., ang] = (d[..., ang] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d).max(axis=-1)


def drop_near_duplicates(kin: Kinematics, XI: np.ndarray, tol: float) -> np.ndarray:
    """Indices of XI (in order) kept by greedy near-duplicate removal (state_distance < tol)."""
    keep: list[int] = []
    for i in range(len(XI)):
        if not keep or state_distance(kin, XI[keep], XI[i][None, :]).min() >= tol:
            keep.append(i)
    return np.array(keep, dtype=np.int64)


def farthest_subset(kin: Kinematics, XI: np.ndarray, k: int, first: int = 1) -> np.ndarray:
    """Indices (ascending) of at most ``k`` rows of XI spread farthest apart in
    ``state_distance`` (greedy k-centre): rows 0..first−1 are taken first, then each time the
    row farthest from those taken (ties: the earlier row)."""
    if len(XI) <= k:
        return np.arange(len(XI), dtype=np.int64)
    taken = list(range(min(first, k)))
    gap = np.full(len(XI), np.inf)
    for i in taken:
        gap = np.minimum(gap, state_distance(kin, XI, XI[i][None, :]))
    while len(taken) < k:
        i = int(np.argmax(gap))
        taken.append(i)
        gap = np.minimum(gap, state_distance(kin, XI, XI[i][None, :]))
    return np.sort(np.asarray(taken, np.int64))


def family_cap(max_families: int, n_dof: int) -> int:
    """The cap on families per cluster that ``ik.max_families`` means (0 = none): −1 is 16
    for a robot of at most 6 DOF (a 6R arm has at most 16 IK branches for a pose; the disk's
    free roll is seeded fixed), none for a redundant one (its families sample a continuum, as
    the paper's M_sam does for the UVMS)."""
    if max_families >= 0:
        return int(max_families)
    return 16 if n_dof <= 6 else 0


YAW = 5  # index of the vehicle yaw in ξ of a floating-base robot (chain.py chart)


def full_turn_joints(kin: Kinematics) -> np.ndarray:
    """DOFs of revolute joints whose limits span at least a full turn (q and q ± 2π both allowed)."""
    from propcover.plugins.robot.chain import REVOLUTE

    ch = kin.chain
    cols = [int(ch.xi_index[j]) for j in range(1, len(ch.parent)) if ch.kind[j] == REVOLUTE]
    return np.array([c for c in cols if kin.upper[c] - kin.lower[c] >= 2 * np.pi - 1e-9], dtype=np.int64)


def _wrap_into(XI: np.ndarray, cols: np.ndarray, centre: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Columns ``cols`` moved by multiples of 2π into [centre − π, centre + π), then back inside
    [lo, hi] by ±2π where the window reaches past a limit."""
    v = centre - np.pi + np.mod(XI[..., cols] - (centre - np.pi), 2 * np.pi)
    v = np.where(v > hi, v - 2 * np.pi, v)
    XI[..., cols] = np.where(v < lo, v + 2 * np.pi, v)
    return XI


def wrap_yaw(kin: Kinematics, XI: np.ndarray, center: float) -> np.ndarray:
    """ξ with the vehicle yaw moved into the window [c − π, c + π) (same physical state).

    Yaw and yaw ± 2π are the same heading, but a straight C-space line between them
    spins the vehicle by a full turn; so every exemplar solution is represented in one
    window, and neighbouring headings get neighbouring yaw values unless they straddle
    the cut at c ± π. Fixed-base robots: the same for every joint that turns a full turn
    or more (``full_turn_joints``, e.g. a UR5's ±2π joints), in the window around its home
    angle, so two families that are one physical configuration 2π apart become one (a lift-off
    between them would unwind a joint by a full turn for nothing).
    """
    XI = np.array(XI, dtype=float)
    if kin.chain.floating_base:
        lo = center - np.pi
        XI[..., YAW] = lo + np.mod(XI[..., YAW] - lo, 2 * np.pi)
    else:
        cols = full_turn_joints(kin)
        if len(cols):
            XI = _wrap_into(XI, cols, np.asarray(kin.spec.home, float)[cols], kin.lower[cols], kin.upper[cols])
    return XI


def wrap_yaw_near(kin: Kinematics, XI: np.ndarray, REF: np.ndarray) -> np.ndarray:
    """ξ with each yaw moved by a multiple of 2π to lie within π of the reference's yaw.

    Used after propagation: family k at point j stays on the yaw branch of family k at
    the exemplar (the solver moves continuously, so this only guards against a solver
    that reports an equivalent heading on another branch). Fixed base: the same for its
    full-turn joints (``wrap_yaw``).
    """
    XI = np.array(XI, dtype=float)
    if kin.chain.floating_base:
        ref = np.asarray(REF, dtype=float)[..., YAW]
        XI[..., YAW] = ref + np.mod(XI[..., YAW] - ref + np.pi, 2 * np.pi) - np.pi
    else:  # fixed base: each full-turn joint within π of the reference's (inside its limits)
        cols = full_turn_joints(kin)
        if len(cols):
            XI = _wrap_into(XI, cols, np.asarray(REF, dtype=float)[..., cols], kin.lower[cols], kin.upper[cols])
    return XI


def tool_spin_dofs(kin: Kinematics, samples: int = 8, seed: int = 0, tol: float = 1e-6) -> np.ndarray:
    """DOFs (indices into ξ) that move neither k_t nor σ_t: the tool's spin about its own axis.

    A DOF whose columns of J_p and J_n vanish at random configurations within the limits
    only rotates the tool about σ_t through k_t (for the UVMS: the wrist roll axis_b, whose
    axis is the forearm axis that carries the tool). For a rotating disk that rotation is
    redundant: it changes no constraint of eq. (2) and no connection test of eq. (4)/(5).
    ``tol`` is on the largest column norm (the URDF's 9-digit angles leave ~1e-9).
    """
    lo = np.where(np.isfinite(kin.lower), kin.lower, -np.pi)
    hi = np.where(np.isfinite(kin.upper), kin.upper, np.pi)
    if kin.chain.floating_base:
        lo, hi = lo.copy(), hi.copy()
        lo[:6] = np.maximum(lo[:6], -1.0)  # any base pose will do: keep the chart regular
        hi[:6] = np.minimum(hi[:6], 1.0)
    XI = np.random.default_rng(seed).uniform(lo, hi, size=(samples, kin.n))
    Jp, Jn = kin.tool_jacobians(XI)
    col = np.sqrt((Jp ** 2).sum(axis=1) + (Jn ** 2).sum(axis=1)).max(axis=0)  # (n,)
    return np.flatnonzero(col <= tol)


def _rpy_from_matrix(R: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw of rotation matrices (B,3,3) -> (B,3), inverse of rpy_matrix."""
    pitch = np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], axis=1)


def vehicle_seed(kin: Kinematics, Q: np.ndarray, p_a: np.ndarray, n_a: np.ndarray,
                 yaw_center: float | None = None) -> np.ndarray:
    """Full seeds ξ (B,n) for arm seeds Q (B,m) at targets (p_a, n_a) (B,3).

    The base pose is the one that puts the tool of arm configuration q *exactly* on the
    target, k_t = p_a and σ_t = −n_a; the one free rotation about the tool axis is chosen
    to keep the vehicle as level as possible (its z-axis closest to world up). So a seed
    satisfies (2b)–(2c) by construction, and (2a) = 0 when it also satisfies the limits
    and (2e). With ``yaw_center`` the yaw is put into [c − π, c + π) (``wrap_yaw``),
    otherwise it is atan2's (−π, π]. Fixed-base robots: ξ = q.
    """
    Q = np.atleast_2d(Q)
    B = len(Q)
    if not kin.chain.floating_base:
        return Q.copy()
    XI = np.zeros((B, kin.n))
    XI[:, 6:] = Q
    T = kin.frame_pose(XI, kin.spec.tool_frame)  # tool in the base frame (base at identity)
    R_bt, p_bt = T[:, :3, :3], T[:, :3, 3]
    x = -np.atleast_2d(n_a)
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    t1, t2 = tangent_basis(x)
    R0 = np.stack([x, t1, t2], axis=2)  # a world tool orientation with x-axis −n_a
    # R_wt(ψ) = R0 · R_x(ψ); vehicle z in world = R_wt R_bt^T e_z = R0 R_x(ψ) u
    u = np.einsum("bji,bj->bi", R_bt, np.broadcast_to([0.0, 0.0, 1.0], (B, 3)))  # R_bt^T e_z
    w = np.einsum("bji,j->bi", R0, np.array([0.0, 0.0, 1.0]))  # R0^T e_z
    # e_z · R0 R_x(ψ) u = w · R_x(ψ) u = w0 u0 + cosψ (w1 u1 + w2 u2) + sinψ (w2 u1 − w1 u2)
    a = w[:, 1] * u[:, 1] + w[:, 2] * u[:, 2]
    b = w[:, 2] * u[:, 1] - w[:, 1] * u[:, 2]
    psi = np.arctan2(b, a)
    c, s = np.cos(psi), np.sin(psi)
    Rx = np.zeros((B, 3, 3))
    Rx[:, 0, 0] = 1.0
    Rx[:, 1, 1], Rx[:, 1, 2], Rx[:, 2, 1], Rx[:, 2, 2] = c, -s, s, c
    R_wt = R0 @ Rx
    R_wb = R_wt @ R_bt.transpose(0, 2, 1)
    p_wb = np.atleast_2d(p_a) - np.einsum("bij,bj->bi", R_wb, p_bt)
    XI[:, :3] = p_wb
    XI[:, 3:6] = _rpy_from_matrix(R_wb)
    return XI if yaw_center is None else wrap_yaw(kin, XI, yaw_center)


@dataclass
class Verdict:
    """Per-configuration outcome of :meth:`IKValidator.check`."""

    code: np.ndarray  # (B,) OK | NO_IK | CLEARANCE | NO_GO | COLLISION
    d_O: np.ndarray  # (B,) [m]
    pos_err: np.ndarray  # (B,) ‖k_t − p_a‖ [m]
    ori_err: np.ndarray  # (B,) |σ_t·n_a + 1|


class IKValidator:
    """The one validity test of an IK solution (both plugins, and nothing else, use it).

    A configuration ξ solves f_IK for (p_a, n_a) iff
      ‖k_t(ξ) − p_a‖ ≤ τ_p, |σ_t(ξ)·n_a + 1| ≤ τ_o, ξ_min ≤ ξ ≤ ξ_max        (2b)–(2d)
      σ_v(ξ)·(k_t(ξ) − η_p) ≥ d_safe  (a vehicle only)                       (2e)
      every collision sphere outside the no-go regions, d_O(ξ) > 0, and (robots with
      self-collision pairs) every pair apart.
    Failures are reported by the first test that fails in that order.
    """

    def __init__(self, checker: CollisionChecker, tau_p_m: float, tau_o: float) -> None:
        self.checker = checker
        self.kin: Kinematics = checker.kin
        self.tau_p = float(tau_p_m)
        self.tau_o = float(tau_o)
        self.d_safe = float(checker.robot.d_safe_m)
        self.no_go = list(checker.model.no_go)
        self.radii = np.asarray(checker.robot.sphere_radius, dtype=float)

    def check(self, XI: np.ndarray, p_a: np.ndarray, n_a: np.ndarray) -> Verdict:
        XI = np.atleast_2d(np.asarray(XI, dtype=float))
        B = len(XI)
        finite = np.all(np.isfinite(XI), axis=1)
        X = np.where(finite[:, None], XI, np.asarray(self.kin.spec.home, float)[None, :])
        ev = self.kin.evaluate(X)
        pos_err = np.linalg.norm(ev["p_t"] - np.broadcast_to(p_a, (B, 3)), axis=1)
        ori_err = np.abs(np.einsum("bi,bi->b", ev["n_t"], np.broadcast_to(n_a, (B, 3))) + 1.0)
        pose_ok = finite & (pos_err <= self.tau_p) & (ori_err <= self.tau_o) & self.kin.within_limits(X, LIMIT_TOL)
        margin = self.checker.margin_m  # the collision model's planning margin δ
        if self.kin.spec.vehicle_clearance_applies:
            clear_ok = ev["clearance"] >= self.d_safe + margin - CLEARANCE_TOL
        else:
            clear_ok = np.ones(B, dtype=bool)
        centres = self.kin.sphere_centers(X)
        if self.no_go:
            ng = (nogo_signed_distance(centres.reshape(-1, 3), self.no_go).reshape(B, -1) - self.radii).min(axis=1)
        else:
            ng = np.full(B, np.inf)
        d = self.checker.sphere_clearance(centres).min(axis=1).astype(float)
        code = np.full(B, OK, dtype=np.int64)
        code[d <= margin] = COLLISION
        d_self = self.checker.self_distance(centres)
        if d_self is not None:  # the arm folded into itself counts as a collision
            code[d_self <= margin] = COLLISION
        code[ng <= margin] = NO_GO
        code[~clear_ok] = CLEARANCE
        code[~pose_ok] = NO_IK
        return Verdict(code=code, d_O=d, pos_err=pos_err, ori_err=ori_err)


#: how far a failed attempt got, for the reason a point is removed (higher = further)
_RANK = {NO_IK: 0, CLEARANCE: 1, NO_GO: 2, COLLISION: 3}


def removal_reason(codes: np.ndarray) -> int:
    """Reason a point has no valid solution: the failure of the attempt that got furthest."""
    codes = np.asarray(codes)
    codes = codes[codes != OK]
    if len(codes) == 0:
        return NO_IK
    return int(max(codes.tolist(), key=lambda c: _RANK[int(c)]))


__all__ = ["IKValidator", "Verdict", "vehicle_seed", "wrap_yaw", "wrap_yaw_near", "tool_spin_dofs", "drop_near_duplicates", "state_distance", "tangent_basis",
           "removal_reason"]
