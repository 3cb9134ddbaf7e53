"""Two solvers of eq. (2) behind one interface: ``solve(P, N, X0, REF, W) -> XI``.

For a batch of targets (p_a, n_a) (B,3), starting points X0 (B,n), references REF (B,n)
and diagonal weights W (B,n), both approximately solve

    min Σ_i W_i (ξ_i − REF_i)²  s.t.  k_t(ξ) = p_a, σ_t(ξ) ⟂ t1, t2 with σ_t·n_a < 0,
                                       ξ_min ≤ ξ ≤ ξ_max, σ_v·(k_t − η_p) ≥ d_safe.

J = ‖q − q_sam‖² (exemplar sampling) is W = [ε…ε, 1…1] with REF = the seed, and
J = ‖ξ − ξ^k‖²_A (propagation) is W = diag(A), REF = ξ^k. The normal condition (2c) is
written as two tangent components plus a sign condition, because σ_t·n_a = −1 (or the
3-vector equality) has a rank-deficient constraint Jacobian at the solution (LICQ
fails, IPOPT struggles). Neither solver decides validity: that is ``IKValidator``'s job.
"""
from __future__ import annotations

import hashlib

import casadi as ca
import numpy as np

from propcover.plugins.ik.problem import tangent_basis
from propcover.plugins.robot.casadi_fk import symbolic_frame, symbolic_joint_poses
from propcover.plugins.robot.kinematics import Kinematics

CLEARANCE_MARGIN = 1e-6  # solvers aim for (2e) with this margin [m]
SIGN_BOUND = -0.5  # σ_t·n_a ≤ this: selects σ_t = −n_a over +n_a, inactive at the solution

_SOLVER_CACHE: dict[str, "CasadiIKSolver"] = {}


class CasadiIKSolver:
    """Eq. (2) with CasADi nlpsol + IPOPT on the symbolic FK; built once, reused for all solves."""

    def __init__(self, kin: Kinematics, max_iter: int = 100, tol: float = 1e-9) -> None:
        self.kin = kin
        spec = kin.spec
        n = kin.n
        xi = ca.SX.sym("xi", n)
        par = ca.SX.sym("par", 12 + 2 * n)  # p_a, t1, t2, n_a, ref, w
        p_a, t1, t2, n_a = par[0:3], par[3:6], par[6:9], par[9:12]
        ref, w = par[12:12 + n], par[12 + n:12 + 2 * n]
        poses = symbolic_joint_poses(kin.chain, xi)
        Rt, pt = symbolic_frame(kin.chain, poses, spec.tool_frame)
        Rv, pv = symbolic_frame(kin.chain, poses, spec.vehicle_frame)
        nt, sv = Rt[:, 0], Rv[:, 0]
        f = ca.sum1(w * (xi - ref) ** 2)
        g = ca.vertcat(pt - p_a, ca.dot(nt, t1), ca.dot(nt, t2), ca.dot(nt, n_a), ca.dot(sv, pt - pv))
        d_min = spec.d_safe_m + CLEARANCE_MARGIN if spec.vehicle_clearance_applies else -np.inf  # (2e)
        self.lbg = np.r_[np.zeros(5), -np.inf, d_min]
        self.ubg = np.r_[np.zeros(5), SIGN_BOUND, np.inf]
        opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": max_iter,
                "ipopt.tol": tol, "ipopt.constr_viol_tol": 1e-9, "ipopt.bound_relax_factor": 0.0,
                "ipopt.mu_strategy": "adaptive", "error_on_fail": False}
        self.solver = ca.nlpsol("f_IK", "ipopt", {"x": xi, "p": par, "f": f, "g": g}, opts)
        self.lbx = np.where(np.isfinite(spec.pos_lower), spec.pos_lower, -1e19)
        self.ubx = np.where(np.isfinite(spec.pos_upper), spec.pos_upper, 1e19)
        self.solves = 0

    @classmethod
    def cached(cls, kin: Kinematics, max_iter: int = 100) -> "CasadiIKSolver":
        """One solver per robot and setting in this process (the expensive part is building it)."""
        key = hashlib.sha256(f"{kin.spec.urdf}|{kin.spec.tool_frame}|{kin.spec.vehicle_frame}|"
                             f"{kin.spec.floating_base}|{kin.spec.d_safe_m}|{max_iter}|"
                             f"{kin.lower.tobytes().hex()}|{kin.upper.tobytes().hex()}".encode()).hexdigest()
        if key not in _SOLVER_CACHE:
            _SOLVER_CACHE[key] = cls(kin, max_iter=max_iter)
        return _SOLVER_CACHE[key]

    def solve(self, P: np.ndarray, N: np.ndarray, X0: np.ndarray, REF: np.ndarray, W: np.ndarray) -> np.ndarray:
        """One IPOPT solve per row, warm-started at X0; returns ξ clipped into the limits."""
        P, N = np.atleast_2d(P), np.atleast_2d(N)
        B = len(X0)
        t1, t2 = tangent_basis(N)
        out = np.empty((B, self.kin.n))
        x0s = np.clip(X0, self.lbx, self.ubx)
        for b in range(B):
            par = np.r_[P[b], t1[b], t2[b], N[b], REF[b], W[b]]
            sol = self.solver(x0=x0s[b], p=par, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
            out[b] = np.asarray(sol["x"]).ravel()
        self.solves += B
        return np.clip(out, self.lbx, self.ubx)


class DLSIKSolver:
    """Batched damped least squares (weighted Gauss–Newton) with a null-space objective.

    Per iteration, for all rows at once: residual r = [k_t − p_a; w_o(σ_t + n_a)] (plus
    a clearance row when (2e) is violated), weighted pseudo-inverse J⁺ = W⁻¹Jᵀ(JW⁻¹Jᵀ + λ²I)⁻¹
    (the minimum-‖Δξ‖_W step, consistent with the objective's metric), a null-space pull
    (I − J⁺J)·(REF − ξ) toward the reference, a step cap, and projection onto the limits.
    The final iterations drop the null-space pull to converge the task tightly.
    """

    def __init__(self, kin: Kinematics, iters: int = 60, polish_iters: int = 15, damping: float = 1e-3,
                 null_gain: float = 0.5, max_step: float = 0.15, w_orient: float = 0.2) -> None:
        self.kin = kin
        self.iters, self.polish = iters, polish_iters
        self.lam2 = damping ** 2
        self.null_gain, self.max_step, self.w_o = null_gain, max_step, w_orient
        spec = kin.spec
        self.lo = np.where(np.isfinite(spec.pos_lower), spec.pos_lower, -1e19)
        self.hi = np.where(np.isfinite(spec.pos_upper), spec.pos_upper, 1e19)
        self.target_c = spec.d_safe_m + 1e-4 if spec.vehicle_clearance_applies else -np.inf  # (2e): vehicles only
        self.solves = 0

    def solve(self, P: np.ndarray, N: np.ndarray, X0: np.ndarray, REF: np.ndarray, W: np.ndarray) -> np.ndarray:
        kin = self.kin
        P, N = np.atleast_2d(P), np.atleast_2d(N)
        X = np.clip(np.array(X0, dtype=float), self.lo, self.hi)
        B, n = X.shape
        Winv = 1.0 / np.maximum(W, 1e-9)  # (B, n)
        eye = np.eye(n)
        for it in range(self.iters + self.polish):
            Jp, Jn = kin.tool_jacobians(X)
            ev = kin.evaluate(X)
            c = ev["clearance"] - self.target_c
            active = c < 0
            r = np.concatenate([ev["p_t"] - P, self.w_o * (ev["n_t"] + N), np.where(active, c, 0.0)[:, None]], axis=1)
            Jc = kin.clearance_jacobian(X) * active[:, None]
            J = np.concatenate([Jp, self.w_o * Jn, Jc[:, None, :]], axis=1)  # (B, 7, n)
            # limits: a DOF at a bound whose unconstrained step pushes outward is frozen
            JW = J * Winv[:, None, :]
            A = JW @ J.transpose(0, 2, 1) + self.lam2 * np.eye(7)
            y = np.linalg.solve(A, r[:, :, None])[:, :, 0]
            step = -np.einsum("bkn,bk->bn", JW, y)
            frozen = ((X <= self.lo + 1e-12) & (step < 0)) | ((X >= self.hi - 1e-12) & (step > 0))
            if frozen.any():
                Wf = np.where(frozen, 0.0, Winv)
                JW = J * Wf[:, None, :]
                A = JW @ J.transpose(0, 2, 1) + self.lam2 * np.eye(7)
                y = np.linalg.solve(A, r[:, :, None])[:, :, 0]
                step = -np.einsum("bkn,bk->bn", JW, y)
            else:
                Wf = Winv
            if it < self.iters and self.null_gain > 0:
                # null-space projector of the weighted pseudo-inverse: I − W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹J
                Jpinv = np.einsum("bkn,bkl->bnl", JW, np.linalg.inv(A))  # (B, n, 7)
                Nproj = eye - Jpinv @ J
                pull = self.null_gain * np.where(Wf > 0, REF - X, 0.0)
                step = step + np.einsum("bij,bj->bi", Nproj, pull)
            scale = np.maximum(1.0, np.abs(step).max(axis=1) / self.max_step)
            X = np.clip(X + step / scale[:, None], self.lo, self.hi)
            if np.abs(step).max() < 1e-10:  # every row has converged (task and objective)
                break
        self.solves += B
        return X
