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

Dense contact check (our addition beyond eq. 4, ``contact_check``, default on): between
its N_lin states the interpolated tool can leave the surface by more than τ_p
(docs/stages/motion.md). So (4a) and (4b) are also checked at every state of the
segment at the resolution of :meth:`Connector.contact_fractions` (tool travel at most
``contact_step_m`` and tool-axis turn at most ``contact_step_rad`` between checked states,
from a Lipschitz bound of k_t, σ_t; endpoints included), and, when the Connector is given
the surface meshes (``surface``, a ``contact.surface.SurfaceDistance``), the same states
must also satisfy the verifier's own contact rule: distance to the closest point on the
pressed face ≤ τ_p and |σ_t·n + 1| ≤ τ_o with its normal (cone on a sharp edge): the
lerp between neighbouring samples is a chord of the curved blade, so closeness to it
alone does not bound what the verifier measures.

f_S(ξ_a, ξ_b): ξ*_i = f_IK(‖ξ − ξ_lerp^i‖_A, x_lerp^i) at the same fractions, then
f_lin on every consecutive pair of [ξ_a, ξ*_1, …, ξ*_N, ξ_b] with the matching
point-normal pairs; ℓ_S = Σ ‖Δξ‖_A of that piecewise-linear path.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.motion.cspace import a_norm, lerp, lerp_fractions, slerp, slerp_each


CONTACT_BLOCK_STATES = 200_000  # dense states per block of the contact check (memory bound)


@dataclass(frozen=True)
class ConnectorSettings:
    """Tolerances of eq. (4)/(5) (paper Section IV defaults)."""

    n_lin: int = 2  # N_lin
    tau_p_m: float = 0.005  # τ_p [m]
    tau_o: float = 0.2  # τ_o
    motion_check: bool = True  # also certify ξ_a → ξ_b with the checker's motion check
    a_diag: tuple[float, ...] = ()  # diagonal of A, () = identity
    a_metric: str = "identity"  # with a_diag = (): "identity" | "velocity" (1 / v_max²) | "auto" (cspace.metric_diag)
    ik_solver: str = "dls"  # f_IK of f_S: "dls" (the IK family's DLSIKSolver) | "projection"
    ik_repair: bool = False  # f_IK of f_S: push failed solutions out of collision in the task null space (ik.repair)
    contact_check: bool = True  # dense (4a)/(4b) (+ surface mesh) check along the segment (beyond eq. 4)
    contact_step_m: float = 0.002  # max tool travel between densely checked states [m]
    contact_step_rad: float = 0.02  # max tool-axis turn between densely checked states [rad]
    edge_tol_m: float = 2e-4  # normal cone on a sharp edge: faces this close (as verify's edge_tol_m) [m]
    crease_angle_deg: float = 60.0  # surface normals smoothed within this angle (as verify's)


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
    surface: Any = None  # contact.surface.SurfaceDistance of the surfaces to clean, or None (lerp targets only)
    A: np.ndarray = field(init=False)
    _lip: tuple[np.ndarray, np.ndarray] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        from propcover.motion.cspace import metric_diag

        s = self.settings
        # the spec only where the metric reads it: kinematics stand-ins of the tests have none
        spec = self.kin.spec if s.a_metric != "identity" and not s.a_diag else None
        self.A = metric_diag(list(s.a_diag), s.a_metric, self.kin.n, spec)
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
        if s.contact_check:
            idx = np.flatnonzero(ok)
            if idx.size:
                ok[idx] = self.contact_valid(XA[idx], XB[idx], np.atleast_2d(PA)[idx], np.atleast_2d(NA)[idx],
                                             np.atleast_2d(PB)[idx], np.atleast_2d(NB)[idx])
        if s.motion_check:
            idx = np.flatnonzero(ok)
            if idx.size:
                ok[idx] = self.checker.motions_valid(XA[idx], XB[idx])
        return ok

    # ------------------------------------------------------------------ dense contact check
    def tool_lipschitz(self) -> tuple[np.ndarray, np.ndarray]:
        """(L_p, L_n), each (n,): bounds on the speed of k_t and of σ_t per unit of each ξ_i.

        Column norms of the tool Jacobians at 256 random configurations within the limits
        (fixed seed), times 1.25, as ``CollisionChecker.lipschitz`` does for the spheres.
        """
        if self._lip is None:
            rng = np.random.default_rng(12345)
            robot = self.checker.robot
            lo = np.asarray(robot.pos_lower, float)
            hi = np.asarray(robot.pos_upper, float)
            lo = np.where(np.isfinite(lo), lo, -np.pi)
            hi = np.where(np.isfinite(hi), hi, np.pi)
            X = rng.uniform(lo, hi, size=(256, self.kin.n))
            Jp, Jn = self.kin.tool_jacobians(X)
            self._lip = (1.25 * np.linalg.norm(Jp, axis=1).max(axis=0), 1.25 * np.linalg.norm(Jn, axis=1).max(axis=0))
        return self._lip

    def contact_fractions(self, XA: np.ndarray, XB: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment index (K,), fraction t (K,)) of the densely checked states of B segments.

        Segment b gets N_b + 1 states t = 0, 1/N_b, …, 1 with N_b = max(N_lin + 1,
        ⌈travel_p / contact_step_m⌉, ⌈travel_n / contact_step_rad⌉), travel = L·|ξ_b − ξ_a|
        the Lipschitz bounds on the tool point's travel and the tool axis' turn.
        """
        s = self.settings
        Lp, Ln = self.tool_lipschitz()
        d = np.abs(XB - XA)
        N = np.maximum.reduce([np.full(len(XA), s.n_lin + 1, dtype=np.int64),
                               np.ceil(d @ Lp / s.contact_step_m).astype(np.int64),
                               np.ceil(d @ Ln / s.contact_step_rad).astype(np.int64)])
        counts = N + 1
        seg = np.repeat(np.arange(len(XA)), counts)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        k = np.arange(int(counts.sum())) - np.repeat(starts, counts)
        return seg, k / N[seg]

    def contact_valid(self, XA: np.ndarray, XB: np.ndarray, PA: np.ndarray, NA: np.ndarray,
                      PB: np.ndarray, NB: np.ndarray) -> np.ndarray:
        """Dense (4a)/(4b) on the lerp/slerp targets, and the verifier's contact rule on the
        surface meshes when ``surface`` is set, along B straight segments -> bool (B,).

        Segments are checked in blocks of at most ``CONTACT_BLOCK_STATES`` dense states, so
        memory stays bounded however many family pairs a stage connects (a sweep job ran
        out of 24 GiB checking all HL pairs at once)."""
        seg_all, t_all = self.contact_fractions(XA, XB)  # seg_all is sorted (one run per segment)
        counts = np.bincount(seg_all, minlength=len(XA))
        out = np.zeros(len(XA), dtype=bool)
        start = 0
        while start < len(XA):
            total = np.cumsum(counts[start:])
            stop = start + max(1, int(np.searchsorted(total, CONTACT_BLOCK_STATES, side="right")))
            lo, hi = np.searchsorted(seg_all, [start, stop])
            sl = slice(start, stop)
            out[sl] = self._contact_valid_block(XA[sl], XB[sl], PA[sl], NA[sl], PB[sl], NB[sl],
                                                seg_all[lo:hi] - start, t_all[lo:hi])
            start = stop
        return out

    def _contact_valid_block(self, XA: np.ndarray, XB: np.ndarray, PA: np.ndarray, NA: np.ndarray,
                             PB: np.ndarray, NB: np.ndarray, seg: np.ndarray, t: np.ndarray) -> np.ndarray:
        """One block of :meth:`contact_valid`; ``seg``/``t`` are its dense states (block-local ids)."""
        s = self.settings
        B = len(XA)
        if B == 0:
            return np.zeros(0, dtype=bool)
        X = XA[seg] + t[:, None] * (XB - XA)[seg]
        p, sig = self.kin.tool_pose(X)
        Pl = PA[seg] + t[:, None] * (PB - PA)[seg]
        Nl = slerp_each(NA[seg], NB[seg], t)
        good = np.linalg.norm(p - Pl, axis=1) <= s.tau_p_m  # (4a) densely
        good &= np.abs(np.einsum("ki,ki->k", sig, Nl) + 1.0) <= s.tau_o  # (4b) densely
        if self.surface is not None:
            # only where the lerp check passed, and only on segments not already refused
            seg_ok = np.ones(B, dtype=bool)
            np.logical_and.at(seg_ok, seg, good)
            idx = np.flatnonzero(seg_ok[seg])
            if idx.size:
                dist, err = self.surface.orientation_error(p[idx], sig[idx], edge_tol_m=s.edge_tol_m,
                                                            decide=(s.tau_p_m, s.tau_o))
                good[idx] &= (dist <= s.tau_p_m) & (err <= s.tau_o)
        ok = np.ones(B, dtype=bool)
        np.logical_and.at(ok, seg, good)
        return ok

    def project_targets(self, P: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Move interpolated targets x_lerp onto the surface mesh (closest point on the face
        whose normal agrees with the slerped one, and that face's normal).

        Our addition to eq. (5): on a curved blade the chord between two surface points
        lies inside the blade by its sagitta (up to ~4.5 mm between neighbours here, more
        between exemplars), so IK at the raw lerp would put the tool into the surface and
        the contact check (or the verifier) would refuse the piecewise-linear path.
        Targets with no such face nearby are kept as they are.
        """
        shape = P.shape
        dist, normal, where = self.surface.closest(P.reshape(-1, 3), press_dir=-N.reshape(-1, 3))
        ok = np.isfinite(dist) & np.all(np.isfinite(where), axis=1)
        P2, N2 = P.reshape(-1, 3).copy(), N.reshape(-1, 3).copy()
        P2[ok], N2[ok] = where[ok], normal[ok]
        return P2.reshape(shape), N2.reshape(shape)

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
        if self.surface is not None:
            Pl, Nl = self.project_targets(Pl, Nl)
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
    check would refuse). With ``repair``, a solution that fails is pushed out of
    collision in the task's null space (``propcover.plugins.ik.repair``) and validated again.
    """

    def __init__(self, kin: Any, checker: Any, A: np.ndarray, tau_p_m: float, tau_o: float,
                 repair: bool = False) -> None:
        from propcover.plugins.ik.problem import IKValidator
        from propcover.plugins.ik.solvers import DLSIKSolver

        self.solver = DLSIKSolver(kin)
        self.validator = IKValidator(checker, tau_p_m, tau_o)
        self.checker = checker
        self.A = A
        self.repair = repair
        self.kin = kin

    def solve(self, P: np.ndarray, N: np.ndarray, seeds: np.ndarray, tilt: float = 0.0
              ) -> tuple[np.ndarray, np.ndarray]:
        """(ξ (B,n), ok (B,)); ``tilt``: the repair may tilt the tool axis (``ik.repair``)."""
        from propcover.plugins.ik.problem import OK

        if len(seeds) == 0:
            return np.array(seeds, dtype=float), np.zeros(0, dtype=bool)
        W = np.broadcast_to(self.A, seeds.shape)
        X = self.solver.solve(P, N, seeds, seeds, W)
        ok = self.validator.check(X, P, N).code == OK
        ok &= self.checker.valid(X)
        bad = np.flatnonzero(~ok)
        if self.repair and len(bad):
            from propcover.plugins.ik.repair import repair

            Xr = repair(self.kin, lambda q: np.asarray(self.checker.sdf(q), float), X[bad], P[bad], N[bad],
                        tilt=tilt)
            good = (self.validator.check(Xr, P[bad], N[bad]).code == OK) & self.checker.valid(Xr)
            X[bad[good]] = Xr[good]
            ok[bad[good]] = True
        return X, ok


def make_ik(kind: str, kin: Any, checker: Any, A: np.ndarray, settings: ConnectorSettings) -> Any:
    """The seeded IK of f_S: ``FamilyDLS`` ("dls") or this package's ``ProjectionIK`` ("projection")."""
    if kind == "dls":
        return FamilyDLS(kin, checker, A, settings.tau_p_m, settings.tau_o, repair=settings.ik_repair)
    if kind == "projection":
        from propcover.motion.project import ProjectionIK

        return ProjectionIK(kin, checker, A, tol_p=settings.tau_p_m, tol_o=settings.tau_o)
    from propcover.core.errors import ConfigError

    raise ConfigError(f"ik_solver = {kind!r} is not one of ['dls', 'projection']")
