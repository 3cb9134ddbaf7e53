"""Paper III-B for one input cluster: exemplar sampling, propagation, removal, splitting.

``solve_cluster(setup, job)`` is the unit of work handed to ``ctx.map`` (one input
cluster per item, so results cannot depend on the worker count). Within it:

1. **Exemplar sampling.** Q_sam: M_sam arm configurations uniform within the joint
   limits (one set for the whole run, seeded). For each q_sam the vehicle seed is the
   base pose putting the tool exactly on (p, −n) (``problem.vehicle_seed``); solve
   f_IK(‖q − q_sam‖, x) (vehicle DOFs get weight ``base_weight`` so the problem is not
   singular), keep the valid solutions (``IKValidator``), drop near-duplicates
   (wrapped ∞-norm state distance < ``dup_tol``; first in seed order wins). If the
   exemplar has none, the cluster's points are tried in order of distance from it and
   the first with solutions is promoted; if none has, all are removed.
2. **Propagation.** For every other point j and exemplar solution k, solve
   f_IK(‖ξ − ξ^k‖_A, x_j) warm-started at ξ^k.
   With a family cap (``max_families``, by default 16 for robots of ≤ 6 DOF), the
   farthest-apart solutions (greedy k-centre in the wrapped ∞-norm) are kept.
3. **Removal rule** (fraction ``a``): while fewer than ceil(a·M) exemplar solutions
   reach every remaining point, remove the point whose removal leaves the most
   families reaching all remaining points (ties: the point with fewer successes, then
   the one farther from the exemplar, then the larger id). Then keep only the part of
   the cluster connected (in E_c) to the exemplar.
4. **Splitting.** The removed points, split into E_c-connected pieces, become new
   clusters (exemplar: the piece's point nearest its centroid) and go through 1–4
   again; a piece none of whose points has solutions is removed, each point with the
   reason of its best failed attempt. Each new cluster is a strict subset of its
   parent, so this terminates.
5. Only the families that reached all points are kept, in exemplar-solution order, so
   family k at the exemplar is family k at every point.
6. **Neighbour seeding** (``neighbour_rounds`` > 0, one round by default; 0 = the paper):
   ``neighbour_families`` seeds each updated cluster with its E_C neighbours' exemplar
   solutions, f_IK(‖ξ − ξ_j^ℓ‖_A, x_exemplar), propagates them as in 2 and keeps those
   that reach every point and are not near-duplicates (clusters are not changed).

Decisions for continuous families (so that neighbouring exemplars' families can be
joined by the straight / piecewise-straight connections of eq. (4), (5)):

* **One yaw chart.** Every exemplar solution has its yaw in [c − π, c + π) with
  c = ``yaw_center_rad`` (default π), and propagated solutions stay within π of their
  exemplar's yaw. atan2's cut at ±π lay exactly where the propeller scenes' headings
  are (vehicle aft of / beside the propeller facing forward, yaw ≈ ±π), so equivalent
  headings were on branches 2π apart. With c = π the cut is at yaw = 0 (facing aft from
  forward of the propeller: the hull no-go region). A scene whose robot faces +x (the
  test plate) wants c = 0. The window must lie within the robot's yaw limits.
* **Tool spin seeded mid-range.** DOFs that move neither k_t nor σ_t (``tool_spin_dofs``:
  the UVMS wrist roll axis_b) are seeded at the middle of their range instead of at a
  uniform random value; J then keeps them there, so families do not differ by up to 6 rad
  in a joint that changes nothing of eq. (2), (4), (5).
* **Why families are few** (small scene, M_sam = 100, a = 0.5): of the 100 exemplar solves
  77–87 % end with the vehicle in a no-go region and 6–15 % in collision (J = ‖q − q_sam‖
  keeps the arm at its random seed, so the seed decides where the vehicle lands), while
  near-duplicates are < 1 %. Propagation losses are collisions. The removal rule removes
  only points that no kept family reaches, and the removed points all have no valid
  solution at all, so neither removal nor de-duplication loses good families; M_sam, a,
  τ_p, τ_o are kept at the paper's values.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.plugins.ik.artifacts import COLLISION, OK
from propcover.plugins.ik.problem import (IKValidator, drop_near_duplicates, farthest_subset, removal_reason,
                                          tool_spin_dofs, vehicle_seed, wrap_yaw, wrap_yaw_near)
from propcover.plugins.robot.artifacts import RobotSpec

_CTX_CACHE: dict[str, Any] = {}


@dataclass
class IKSetup:
    """Everything a worker needs, shared by all jobs of one stage run (picklable)."""

    key: str  # content digest of robot + collision + params (per-process cache key)
    robot: RobotSpec
    collision: Any  # CollisionModel
    points: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3) outward
    edges: np.ndarray  # (E, 2)
    solver: str  # "casadi_ipopt" | "batched_dls"
    solver_opts: dict
    m_sam: int
    seed: int
    a: float
    tau_p_m: float
    tau_o: float
    dup_tol: float
    A_diag: list[float]
    base_weight: float
    yaw_center_rad: float = float(np.pi)
    fix_tool_spin: bool = True
    neighbour_gap: float = 0.0
    tilt: float = 0.0  # solutions in collision are repaired with the tool axis tilted within |σ·n + 1| ≤ tilt
    max_families: int = 0  # families per cluster at most (farthest apart; 0 = no cap), problem.family_cap


@dataclass
class ClusterResult:
    """Output of one input cluster: its sub-clusters and removed points (picklable)."""

    source: int
    exemplars: list[int] = field(default_factory=list)
    members: list[np.ndarray] = field(default_factory=list)  # ordered, exemplar first
    families: list[np.ndarray] = field(default_factory=list)  # (M_c, len(members), n)
    d_O: list[np.ndarray] = field(default_factory=list)  # (M_c, len(members))
    removed: list[int] = field(default_factory=list)
    removed_reason: list[int] = field(default_factory=list)
    solves: int = 0
    valid_solves: int = 0
    duplicates: int = 0
    splits: int = 0
    promotions: int = 0


def _context(setup: IKSetup) -> tuple[Any, IKValidator, Any, Any]:
    """(kinematics, validator, solver, collision checker) for this process, built once per setup key."""
    hit = _CTX_CACHE.get(setup.key)
    if hit is None:
        from propcover.plugins.collision.checker import CollisionChecker
        from propcover.plugins.ik.solvers import CasadiIKSolver, DLSIKSolver
        from propcover.plugins.robot.kinematics import Kinematics

        kin = Kinematics(setup.robot)
        checker = CollisionChecker(setup.collision, setup.robot, kinematics=kin)
        validator = IKValidator(checker, setup.tau_p_m, setup.tau_o)
        if setup.solver == "casadi_ipopt":
            solver = CasadiIKSolver.cached(kin, **setup.solver_opts)
        else:
            solver = DLSIKSolver(kin, **setup.solver_opts)
        hit = (kin, validator, solver, checker)
        _CTX_CACHE.clear()  # one setup at a time per process: bounded memory
        _CTX_CACHE[setup.key] = hit
    return hit


def validate_tilted(kin: Any, validator: IKValidator, checker: Any, tilt: float, X: np.ndarray, P: np.ndarray,
                    N: np.ndarray) -> tuple[np.ndarray, Any]:
    """(ξ, verdict) of solutions X at targets (P, N). With ``tilt`` > 0 a solution in
    collision is first repaired with the tool axis tilted within |σ_t·n + 1| ≤ tilt
    (``ik.repair``: that lifts the disk's rim off the hub at the blade roots) and kept if it
    then passes; tilt = 0 is the paper's exact normal (2c)."""
    v = validator.check(X, P, N)
    if tilt > 0:
        bad = np.flatnonzero(v.code == COLLISION)
        if len(bad):
            from propcover.plugins.ik.repair import repair

            Xr = repair(kin, lambda q: np.asarray(checker.sdf(q), float), X[bad], P[bad], N[bad], tilt=tilt)
            vr = validator.check(Xr, P[bad], N[bad])
            good = vr.code == OK
            X = X.copy()
            X[bad[good]] = Xr[good]
            v.code[bad[good]] = OK
            v.d_O[bad[good]] = vr.d_O[good]
    return X, v


def q_samples(robot: RobotSpec, m_sam: int, seed: int, fixed: tuple[int, ...] | np.ndarray = ()) -> np.ndarray:
    """Q_sam: M_sam arm configurations uniform within the joint limits (seeded).

    ``fixed``: arm joints (indices into q, not ξ) set to the middle of their range in
    every sample instead (the tool-spin joint, see ``tool_spin_dofs``). The random draws
    are the same either way, so the other joints' samples do not depend on ``fixed``.
    """
    off = 6 if robot.floating_base else 0
    lo, hi = np.asarray(robot.pos_lower[off:], float), np.asarray(robot.pos_upper[off:], float)
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    Q = np.random.default_rng(seed).uniform(lo, hi, size=(m_sam, len(lo)))
    fixed = np.asarray(fixed, dtype=np.int64)
    if fixed.size:
        Q[:, fixed] = 0.5 * (lo[fixed] + hi[fixed])
    return Q


class _ClusterSolver:
    def __init__(self, setup: IKSetup, res: ClusterResult) -> None:
        self.s = setup
        self.kin, self.validator, self.solver, self.checker = _context(setup)
        self.res = res
        n = self.kin.n
        off = 6 if setup.robot.floating_base else 0
        spin = tool_spin_dofs(self.kin) if setup.fix_tool_spin else np.zeros(0, np.int64)
        self.Q = q_samples(setup.robot, setup.m_sam, setup.seed, fixed=spin[spin >= off] - off)
        self.w_sample = np.r_[np.full(off, setup.base_weight), np.ones(n - off)]
        self.A = np.asarray(setup.A_diag, float) if setup.A_diag else np.ones(n)
        self.sampled: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}  # point -> (sols, d_O, codes)
        self.adj: dict[int, set[int]] = {}

    def set_adjacency(self, members: np.ndarray) -> None:
        mem = set(int(i) for i in members)
        self.adj = {i: set() for i in mem}
        for u, v in self.s.edges:
            if int(u) in mem and int(v) in mem:
                self.adj[int(u)].add(int(v))
                self.adj[int(v)].add(int(u))

    def components(self, nodes: list[int]) -> list[list[int]]:
        """E_c-connected pieces of ``nodes`` (each sorted; pieces ordered by smallest id)."""
        left, out = set(nodes), []
        for start in sorted(nodes):
            if start not in left:
                continue
            stack, comp = [start], []
            left.discard(start)
            while stack:
                u = stack.pop()
                comp.append(u)
                for v in self.adj.get(u, ()):
                    if v in left:
                        left.discard(v)
                        stack.append(v)
            out.append(sorted(comp))
        return out

    def validate(self, X: np.ndarray, P: np.ndarray, N: np.ndarray) -> tuple[np.ndarray, Any]:
        return validate_tilted(self.kin, self.validator, self.checker, self.s.tilt, X, P, N)

    def sample_at(self, j: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Valid, de-duplicated exemplar solutions at point j: (sols (M,n), d_O (M,), all codes)."""
        if j not in self.sampled:
            p, nrm = self.s.points[j], self.s.normals[j]
            M = len(self.Q)
            P, N = np.tile(p, (M, 1)), np.tile(nrm, (M, 1))
            X0 = vehicle_seed(self.kin, self.Q, P, N, yaw_center=self.s.yaw_center_rad)
            W = np.tile(self.w_sample, (M, 1))
            X = wrap_yaw(self.kin, self.solver.solve(P, N, X0, X0, W), self.s.yaw_center_rad)
            X, v = self.validate(X, P, N)
            self.res.solves += M
            ok = np.flatnonzero(v.code == OK)
            self.res.valid_solves += len(ok)
            keep = ok[drop_near_duplicates(self.kin, X[ok], self.s.dup_tol)] if len(ok) else ok
            self.res.duplicates += len(ok) - len(keep)
            if self.s.max_families and len(keep) > self.s.max_families:
                keep = keep[farthest_subset(self.kin, X[keep], self.s.max_families)]
            self.sampled[j] = (X[keep], v.d_O[keep], v.code)
        return self.sampled[j]

    def propagate(self, sols: np.ndarray, targets: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Solve every (target j, family k): (success (T,M), configs (T,M,n), d_O (T,M), codes (T,M))."""
        T, M, n = len(targets), len(sols), self.kin.n
        if T == 0:
            return np.zeros((0, M), bool), np.zeros((0, M, n)), np.zeros((0, M)), np.zeros((0, M), np.int64)
        idx = np.asarray(targets)
        P = np.repeat(self.s.points[idx], M, axis=0)
        N = np.repeat(self.s.normals[idx], M, axis=0)
        X0 = np.tile(sols, (T, 1))
        W = np.tile(self.A, (T * M, 1))
        X = wrap_yaw_near(self.kin, self.solver.solve(P, N, X0, X0, W), X0)
        X, v = self.validate(X, P, N)
        self.res.solves += T * M
        ok = v.code == OK
        self.res.valid_solves += int(ok.sum())
        return ok.reshape(T, M), X.reshape(T, M, n), v.d_O.reshape(T, M), v.code.reshape(T, M)

    def run(self, members: np.ndarray, exemplar: int) -> None:
        self.set_adjacency(members)
        queue: list[tuple[list[int], int]] = [(sorted(int(i) for i in members), int(exemplar))]
        prop_codes: dict[int, list[int]] = {}
        first = True
        while queue:
            mem, ex = queue.pop(0)
            d = np.linalg.norm(self.s.points[mem] - self.s.points[ex], axis=1)
            order = [mem[i] for i in np.lexsort((np.asarray(mem), d))]
            found, sols, dO = None, None, None
            for cand in order:
                s, dd, _ = self.sample_at(cand)
                if len(s):
                    found, sols, dO = cand, s, dd
                    break
            if found is None:
                for j in mem:
                    codes = np.r_[self.sampled[j][2], prop_codes.get(j, [])]
                    self.res.removed.append(j)
                    self.res.removed_reason.append(removal_reason(codes))
                continue
            if found != ex and first:
                self.res.promotions += 1
            first = False
            ex = found
            others = [j for j in order if j != ex]
            ok, X, dP, codes = self.propagate(sols, others)
            for t, j in enumerate(others):
                prop_codes.setdefault(j, []).extend(codes[t].tolist())
            M = len(sols)
            need = math.ceil(self.s.a * M - 1e-12)
            dist = np.linalg.norm(self.s.points[others] - self.s.points[ex], axis=1) if others else np.zeros(0)
            alive = np.ones(len(others), bool)
            while True:
                fails = (~ok[alive]).sum(axis=0)  # per family, failing remaining points
                if (fails == 0).sum() >= need or not alive.any():
                    break
                cand = np.flatnonzero(alive)
                surv = ((fails[None, :] - (~ok[cand]).astype(int)) == 0).sum(axis=1)
                succ = ok[cand].sum(axis=1)
                pick = np.lexsort((-np.asarray(others)[cand], -dist[cand], succ, -surv))[0]
                alive[cand[pick]] = False
            kept = [ex] + [others[t] for t in np.flatnonzero(alive)]
            comp = next(c for c in self.components(kept) if ex in c)
            comp_set = set(comp)
            ordered = [ex] + [j for j in others if j in comp_set]
            rows = [others.index(j) for j in ordered[1:]]
            fam = np.flatnonzero(ok[rows].all(axis=0)) if rows else np.arange(M)
            F = np.empty((len(fam), len(ordered), self.kin.n))
            D = np.empty((len(fam), len(ordered)))
            F[:, 0], D[:, 0] = sols[fam], dO[fam]
            if rows:
                F[:, 1:] = X[rows][:, fam].transpose(1, 0, 2)
                D[:, 1:] = dP[rows][:, fam].T
            self.res.exemplars.append(ex)
            self.res.members.append(np.asarray(ordered, np.int64))
            self.res.families.append(F)
            self.res.d_O.append(D)
            dropped = [j for j in mem if j not in comp_set]
            if dropped:
                self.res.splits += 1
                for piece in self.components(dropped):
                    c = self.s.points[piece].mean(axis=0)
                    dd = np.linalg.norm(self.s.points[piece] - c, axis=1)
                    queue.append((piece, piece[int(np.lexsort((np.asarray(piece), dd))[0])]))


def neighbour_families(setup: IKSetup, job: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Step 6 for one updated cluster: families seeded by its E_C neighbours' exemplar solutions.

    ``job = (members (L,) exemplar first, own exemplar solutions (M, n), seeds (K, n))``.
    Each seed ξ_j^ℓ (an exemplar solution of a neighbouring cluster j) gives an exemplar
    sample f_IK(‖ξ − ξ_j^ℓ‖_A, x_exemplar), which is then propagated as in step 2 and kept
    only if it reaches every point of the cluster (the points are not changed) and is not a
    near-duplicate of an existing family. Only seeds farther than ``neighbour_gap`` (‖·‖_A)
    from every own exemplar solution are used: a seed with an own family that close already
    has its continuation here. Returns (families (K', L, n), d_O (K', L)).
    """
    members, own, seeds = job
    kin, validator, solver, checker = _context(setup)
    n, L = kin.n, len(members)
    empty = (np.zeros((0, L, n)), np.zeros((0, L)))
    A = np.asarray(setup.A_diag, float) if setup.A_diag else np.ones(n)
    if len(seeds) and len(own) and setup.neighbour_gap > 0:
        gap = np.sqrt((((seeds[:, None, :] - own[None, :, :]) ** 2) * A).sum(axis=2)).min(axis=1)
        seeds = seeds[gap > setup.neighbour_gap]
    if len(seeds) == 0:
        return empty
    ex = int(members[0])
    K = len(seeds)
    P, N = np.tile(setup.points[ex], (K, 1)), np.tile(setup.normals[ex], (K, 1))
    X = wrap_yaw_near(kin, solver.solve(P, N, seeds, seeds, np.tile(A, (K, 1))), seeds)
    X, v = validate_tilted(kin, validator, checker, setup.tilt, X, P, N)
    ok = np.flatnonzero(v.code == OK)
    if len(ok) == 0:
        return empty
    both = np.concatenate([own, X[ok]])
    keep = drop_near_duplicates(kin, both, setup.dup_tol)
    if setup.max_families:  # the cap counts the cluster's own families first
        keep = keep[farthest_subset(kin, both[keep], setup.max_families, first=int(np.sum(keep < len(own))))]
    sel = ok[keep[keep >= len(own)] - len(own)]
    if len(sel) == 0:
        return empty
    sols, dO = X[sel], v.d_O[sel]
    F, D = np.empty((len(sel), L, n)), np.empty((len(sel), L))
    F[:, 0], D[:, 0] = sols, dO
    if L > 1:
        others = np.asarray(members[1:], np.int64)
        T, M = len(others), len(sols)
        Pj, Nj = np.repeat(setup.points[others], M, axis=0), np.repeat(setup.normals[others], M, axis=0)
        X0 = np.tile(sols, (T, 1))
        Xj = wrap_yaw_near(kin, solver.solve(Pj, Nj, X0, X0, np.tile(A, (T * M, 1))), X0)
        Xj, vj = validate_tilted(kin, validator, checker, setup.tilt, Xj, Pj, Nj)
        okj = (vj.code == OK).reshape(T, M)
        F[:, 1:] = Xj.reshape(T, M, n).transpose(1, 0, 2)
        D[:, 1:] = vj.d_O.reshape(T, M).T
        full = okj.all(axis=0)
        F, D = F[full], D[full]
    return F, D


def solve_cluster(setup: IKSetup, job: tuple[int, np.ndarray, int]) -> ClusterResult:
    """Paper III-B for input cluster ``job = (cluster id, member sample ids, exemplar id)``."""
    cid, members, exemplar = job
    res = ClusterResult(source=int(cid))
    _ClusterSolver(setup, res).run(np.asarray(members), int(exemplar))
    return res
