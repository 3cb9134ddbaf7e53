"""Surface-constrained connections between IK solutions: f_lin (eq. 4) and f_S (eq. 5).

Both are batched over many pairs (ξ_a, ξ_b) with their point-normal pairs (p_a, n_a),
(p_b, n_b), using the batched kinematics and collision checker.

f_lin(ξ_a, ξ_b) holds iff at the N_lin interior fractions t_i = i/(N_lin+1)
    ‖k_t(ξ_lerp) − p_lerp‖ ≤ τ_p                      (4a)
    |σ_t(ξ_lerp)·n_slerp + 1| ≤ τ_o                   (4b)
    σ_v(ξ_lerp)·(k_t(ξ_lerp) − η_p) ≥ d_safe          (4c)
    d_O(ξ_lerp) > 0 and ξ_lerp within limits          (4d)
and, when ``motion_check`` is on (default), the whole straight segment ξ_a → ξ_b passes
``CollisionChecker.motion_valid`` (collision, clearance and limits at the collision
resolution). Eq. (4) alone checks only N_lin states; the extra check makes every contact
motion of the final path certified, as the independent verification requires.

f_S(ξ_a, ξ_b): ξ*_i = f_IK(‖ξ − ξ_lerp^i‖_A, x_lerp^i) at the same fractions, then
f_lin on every consecutive pair of [ξ_a, ξ*_1, …, ξ*_N, ξ_b] with the matching
point-normal pairs; ℓ_S = Σ ‖Δξ‖_A of that piecewise-linear path.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.plugins.connector.geometry import a_norm, lerp, lerp_fractions, slerp


@dataclass(frozen=True)
class ConnectorSettings:
    """Tolerances of eq. (4)/(5) (paper Section IV defaults)."""

    n_lin: int = 2  # N_lin
    tau_p_m: float = 0.005  # τ_p [m]
    tau_o: float = 0.2  # τ_o
    motion_check: bool = True  # also certify ξ_a → ξ_b with the checker's motion check
    a_diag: tuple[float, ...] = ()  # diagonal of A, () = identity
    ik_solver: str = "dls"  # f_IK of f_S: "dls" (the IK family's DLSIKSolver) | "projection"


@dataclass
class FSResult:
    """Batched f_S result: ok (B,), path (B, N_lin+2, n), length ℓ_S (B,) (inf where not ok)."""

    ok: np.ndarray
    path: np.ndarray
    length: np.ndarray


@dataclass
class Connector:
    """f_lin and f_S for one robot and collision model."""

    kin: Any  # Kinematics
    checker: Any  # CollisionChecker
    settings: ConnectorSettings
    ik: Any = None  # object with solve(P, N, seeds) -> (XI, ok); default: ProjectionIK
    A: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        from propcover.plugins.connector.geometry import a_weights

        self.A = a_weights(list(self.settings.a_diag), self.kin.n)
        if self.ik is None:
            self.ik = make_ik(self.settings.ik_solver, self.kin, self.checker, self.A, self.settings)

    # ------------------------------------------------------------------ f_lin (eq. 4)
    def f_lin(self, XA: np.ndarray, XB: np.ndarray, PA: np.ndarray, NA: np.ndarray,
              PB: np.ndarray, NB: np.ndarray) -> np.ndarray:
        """Eq. (4) for B pairs at once -> bool (B,)."""
        XA, XB = np.atleast_2d(XA), np.atleast_2d(XB)
        B = XA.shape[0]
        if B == 0:
            return np.zeros(0, dtype=bool)
        s = self.settings
        t = lerp_fractions(s.n_lin)
        T = len(t)
        Xl = lerp(XA, XB, t).reshape(B * T, -1)
        Pl = lerp(np.atleast_2d(PA), np.atleast_2d(PB), t).reshape(B * T, 3)
        Nl = slerp(np.atleast_2d(NA), np.atleast_2d(NB), t).reshape(B * T, 3)
        ev = self.kin.evaluate(Xl)
        ok = np.linalg.norm(ev["p_t"] - Pl, axis=1) <= s.tau_p_m  # (4a)
        ok &= np.abs(np.einsum("bi,bi->b", ev["n_t"], Nl) + 1.0) <= s.tau_o  # (4b)
        ok = ok.reshape(B, T).all(axis=1)
        idx = np.flatnonzero(ok)
        if idx.size:
            # (4c), (4d) and limits: the checker's validity on the interior states
            valid = self.checker.valid(Xl.reshape(B, T, -1)[idx].reshape(idx.size * T, -1))
            ok[idx] = valid.reshape(idx.size, T).all(axis=1)
        if s.motion_check:
            idx = np.flatnonzero(ok)
            if idx.size:
                ok[idx] = motions_valid(self.checker, XA[idx], XB[idx])
        return ok

    # ------------------------------------------------------------------ f_S (eq. 5)
    def f_S(self, XA: np.ndarray, XB: np.ndarray, PA: np.ndarray, NA: np.ndarray,
            PB: np.ndarray, NB: np.ndarray) -> FSResult:
        """Eq. (5) for B pairs at once: piecewise-linear surface-constrained connections."""
        XA, XB = np.atleast_2d(XA), np.atleast_2d(XB)
        PA, NA, PB, NB = (np.atleast_2d(v) for v in (PA, NA, PB, NB))
        B, n = XA.shape
        s = self.settings
        t = lerp_fractions(s.n_lin)
        T = len(t)
        path = np.empty((B, T + 2, n))
        path[:, 0], path[:, -1] = XA, XB
        length = np.full(B, np.inf)
        if B == 0:
            return FSResult(np.zeros(0, dtype=bool), path, length)
        seeds = lerp(XA, XB, t)  # (B, T, n)
        Pl = lerp(PA, PB, t)
        Nl = slerp(NA, NB, t)
        Xs, ok_ik = self.ik.solve(Pl.reshape(B * T, 3), Nl.reshape(B * T, 3), seeds.reshape(B * T, n))
        path[:, 1:-1] = Xs.reshape(B, T, n)
        ok = ok_ik.reshape(B, T).all(axis=1)
        idx = np.flatnonzero(ok)
        if idx.size:
            Pseq = np.concatenate([PA[idx, None], Pl[idx], PB[idx, None]], axis=1)  # (b, T+2, 3)
            Nseq = np.concatenate([NA[idx, None], Nl[idx], NB[idx, None]], axis=1)
            Xseq = path[idx]
            m = T + 1
            seg_ok = self.f_lin(Xseq[:, :-1].reshape(-1, n), Xseq[:, 1:].reshape(-1, n),
                                Pseq[:, :-1].reshape(-1, 3), Nseq[:, :-1].reshape(-1, 3),
                                Pseq[:, 1:].reshape(-1, 3), Nseq[:, 1:].reshape(-1, 3))
            ok[idx] = seg_ok.reshape(idx.size, m).all(axis=1)
        good = np.flatnonzero(ok)
        if good.size:
            length[good] = a_norm(np.diff(path[good], axis=1), self.A).sum(axis=1)
        return FSResult(ok, path, length)


class FamilyDLS:
    """f_IK(‖ξ − ξ_seed‖_A, x) with the IK family's batched DLS solver and its validator.

    ``propcover.plugins.ik.solvers.DLSIKSolver.solve(P, N, X0, REF, W)`` with X0 = REF =
    the seed and W = diag(A); a solution counts iff ``IKValidator`` accepts it (the same
    test as the IK stage: (2b)–(2e) within τ_p, τ_o, no-go, d_O > 0) and the collision
    checker's ``valid`` does too (so connections never start from a state the motion
    check would refuse).
    """

    def __init__(self, kin: Any, checker: Any, A: np.ndarray, tau_p_m: float, tau_o: float) -> None:
        from propcover.plugins.ik.problem import IKValidator
        from propcover.plugins.ik.solvers import DLSIKSolver

        self.solver = DLSIKSolver(kin)
        self.validator = IKValidator(checker, tau_p_m, tau_o)
        self.checker = checker
        self.A = A

    def solve(self, P: np.ndarray, N: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        from propcover.plugins.ik.problem import OK

        if len(seeds) == 0:
            return np.array(seeds, dtype=float), np.zeros(0, dtype=bool)
        W = np.broadcast_to(self.A, seeds.shape)
        X = self.solver.solve(P, N, seeds, seeds, W)
        ok = self.validator.check(X, P, N).code == OK
        ok &= self.checker.valid(X)
        return X, ok


def make_ik(kind: str, kin: Any, checker: Any, A: np.ndarray, settings: ConnectorSettings) -> Any:
    """The seeded IK of f_S: ``FamilyDLS`` ("dls") or this package's ``ProjectionIK`` ("projection")."""
    if kind == "dls":
        return FamilyDLS(kin, checker, A, settings.tau_p_m, settings.tau_o)
    if kind == "projection":
        from propcover.plugins.connector.project import ProjectionIK

        return ProjectionIK(kin, checker, A, tol_p=settings.tau_p_m, tol_o=settings.tau_o)
    from propcover.core.errors import ConfigError

    raise ConfigError(f"ik_solver = {kind!r} is not one of ['dls', 'projection']")


def motions_valid(checker: Any, XA: np.ndarray, XB: np.ndarray) -> np.ndarray:
    """``checker.motion_valid(a_k, b_k)`` for a batch of segments, sampled in one batched call.

    Every segment is sampled at the checker's motion step and evaluated in one pass; a
    segment whose samples are all valid and whose Lipschitz sum test holds everywhere is
    accepted exactly as ``motion_valid`` would; the few that need refinement are handed
    to ``motion_valid`` itself, so the answer is always identical to it.
    """
    XA = np.asarray(XA, dtype=np.float64)
    XB = np.asarray(XB, dtype=np.float64)
    B = XA.shape[0]
    out = np.zeros(B, dtype=bool)
    if B == 0:
        return out
    finite = np.all(np.isfinite(XA), axis=1) & np.all(np.isfinite(XB), axis=1)
    L = checker.lipschitz()
    travel = np.abs(XB - XA) @ L
    step = checker.model.motion_step_m
    N = np.maximum(1, np.ceil(travel / step).astype(np.int64))
    N[~finite] = 1
    counts = N + 1
    seg = np.repeat(np.arange(B), counts)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    k = np.arange(counts.sum()) - np.repeat(starts, counts)
    Nr = np.repeat(N, counts)
    tt = np.where(k == Nr, 1.0, k * (1.0 / Nr))  # as np.linspace(0, 1, N + 1) in motion_valid
    Xs = XA[seg] + tt[:, None] * (XB - XA)[seg]
    Xs[~finite[seg]] = 0.0
    ok, d = checker.evaluate(Xs)
    all_ok = np.logical_and.reduceat(ok, starts) & finite
    delta = travel / N
    # sum test between consecutive samples of the same segment
    same = seg[:-1] == seg[1:]
    pair_bad = same & (d[:-1] + d[1:] <= delta[seg[:-1]])
    needs = np.zeros(B, dtype=bool)
    np.logical_or.at(needs, seg[:-1][pair_bad], True)
    out = all_ok & ~needs
    for b in np.flatnonzero(all_ok & needs):
        out[b] = bool(checker.motion_valid(XA[b], XB[b]))
    return out
