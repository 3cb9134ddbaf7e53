"""ik/casadi_ipopt and ik/batched_dls: IK families per cluster (paper III-B).

Both plugins run the same algorithm (``propagate.py``) and accept solutions by the same
test (``problem.IKValidator``); they differ only in the solver of eq. (2)
(``solvers.py``): IPOPT on the CasADi FK (paper-faithful), or batched damped least
squares in numpy (fast). Defaults are the paper's: M_sam = 100, A = I, τ_p = 0.5 cm,
τ_o = 0.2 (d_safe comes with the robot). The fraction ``a`` is not given in the paper:
0.5 is assumed.
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.artifacts import content_digest
from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param, semantic_params
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.connectivity.components import cluster_graph
from propcover.plugins.ik.artifacts import REASONS, IKFamilies
from propcover.plugins.ik.problem import family_cap
from propcover.plugins.ik.propagate import IKSetup, neighbour_families, solve_cluster
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.robot.artifacts import RobotSpec


@dataclass
class IKParams:
    """Params both IK plugins share (paper III-B; ``a`` and the rest beyond M_sam are ours).

    Yaw chart: exemplar solutions have yaw in [c − π, c + π), c = yaw_center_rad, so equivalent
    headings never sit on two branches 2π apart (a C-space line between them would spin the
    vehicle); c = π puts the cut at yaw = 0 (facing aft from forward of the propeller, in the
    hull no-go region), where no solution lives. Tool spin: the wrist roll moves neither k_t nor
    σ_t; seeded at random it would make families differ by up to 6 rad for nothing. Neighbour
    seeding (ours): default scene, rudder 0°: 1 round gives 7 lift-offs (8 surface pieces), 0
    gives 9 (10), for +70 s of HL checks. Tilt: tilt 0.05 keeps 6 more root points (60 → 54
    removed) for 10× the IK time and 1.8× the families, so it is off."""

    m_sam: int = param(100, ge=1, link="paper.m_sam", help="M_sam: arm seeds sampled at each exemplar")
    seed: int = param(0, help="seed of Q_sam")
    a: float = param(0.5, gt=0.0, le=1.0, help="fraction of exemplar solutions that must reach every cluster point")
    tau_p_m: float = param(0.005, gt=0.0, link="paper.tau_p_m", help="τ_p: tool position tolerance [m]")
    tau_o: float = param(0.2, gt=0.0, le=2.0, link="paper.tau_o", help="τ_o: tolerance on |σ_t·n + 1|")
    dup_tol: float = param(0.05, ge=0.0, help="near-duplicate threshold: wrapped ∞-norm of Δξ [m | rad]")
    A_diag: list[float] = param([], help="diagonal of A in ‖ξ − ξ^k‖_A (empty: identity)")
    base_weight: float = param(1e-3, gt=0.0, help="weight of the vehicle DOFs in J = ‖q − q_sam‖ (regularisation)")
    yaw_center_rad: float = param(math.pi, help="centre c of the yaw window [c − π, c + π) of the exemplar "
                                                "solutions [rad]")
    fix_tool_spin: bool = param(True, help="seed the tool-spin joint (moves neither k_t nor σ_t) at mid-range")
    neighbour_rounds: int = param(1, ge=0, help="rounds of seeding each cluster with its E_C neighbours' exemplar "
                                               "solutions (0 = Q_sam seeds only, as the paper)")
    neighbour_gap: float = param(0.5, ge=0.0, help="neighbour seeding uses only the neighbours' solutions farther "
                                                   "than this ‖Δξ‖_A from every family of the cluster (those "
                                                   "without a continuation there; 0 = all)")
    max_families: int = param(-1, ge=-1, help="families per cluster at most, the farthest apart kept (HL pairs grow "
                                              "with their square); -1 = by the DOF count: 16 for robots of ≤ 6 DOF "
                                              "(at most 16 IK branches), no cap beyond; 0 = no cap")
    tilt: float = param(0.0, ge=0.0, help="solutions in collision are repaired with the tool axis tilted within "
                                          "|σ_t·n + 1| ≤ tilt (≤ τ_o; 0 = the paper's exact normal, eq. 2c)")

    def validate(self, where: str) -> None:
        if self.tilt > self.tau_o:
            raise ConfigError(f"{where}.tilt = {self.tilt} exceeds tau_o = {self.tau_o}: the validator would refuse "
                              f"every tilted solution")


@dataclass
class CasadiIKParams(IKParams):
    max_iter: int = param(100, ge=1, help="IPOPT iteration limit per solve")


@dataclass
class DLSIKParams(IKParams):
    iters: int = param(60, ge=1, help="Gauss-Newton iterations with the null-space objective")
    polish_iters: int = param(15, ge=0, help="final iterations on the task only")
    damping: float = param(1e-3, gt=0.0, help="λ of the damped pseudo-inverse")
    null_gain: float = param(0.5, ge=0.0, le=1.0, help="gain of the pull toward the objective's reference")
    max_step: float = param(0.15, gt=0.0, help="cap on the largest |Δξ_i| per iteration [m | rad]")


class _IKStage(Stage):
    family = "ik"
    version = "2"
    inputs = {"samples": Samples, "adjacency": Adjacency, "clusters": Clusters, "robot": RobotSpec,
              "collision": CollisionModel}
    outputs = {"ik": IKFamilies}

    def solver_opts(self) -> dict:
        raise NotImplementedError

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        t0 = time.perf_counter()
        s: Samples = inputs["samples"]
        adj: Adjacency = inputs["adjacency"]
        cl: Clusters = inputs["clusters"]
        robot: RobotSpec = inputs["robot"]
        p = self.params
        N = len(s)
        if len(cl.labels) != N:
            raise InputError(f"clusters label {len(cl.labels)} points but there are {N} samples: "
                             f"the clusters were built for other samples")
        n = len(robot.dof_names)
        if p.A_diag and (len(p.A_diag) != n or min(p.A_diag) <= 0):
            raise ConfigError(f"ik/{self.name}.A_diag = {p.A_diag}: needs {n} positive weights (one per DOF of ξ)")
        if robot.floating_base:
            lo, hi = float(robot.pos_lower[5]), float(robot.pos_upper[5])
            c = p.yaw_center_rad
            if c - math.pi < lo - 1e-9 or c + math.pi > hi + 1e-9:
                raise ConfigError(f"ik/{self.name}.yaw_center_rad = {c}: the yaw window [{c - math.pi:.4f}, "
                                  f"{c + math.pi:.4f}) must lie within the robot's yaw limits [{lo:.4f}, {hi:.4f}]")
        reach_m = check_reach(robot, np.asarray(s.points, float), p.tau_p_m)
        key = hashlib.sha256(json.dumps({"robot": content_digest(robot), "collision": content_digest(inputs["collision"]),
                                         "params": semantic_params(p), "plugin": self.name}, sort_keys=True).encode()
                             ).hexdigest()
        setup = IKSetup(key=key, robot=robot, collision=inputs["collision"],
                        points=np.asarray(s.points, float), normals=np.asarray(s.normals, float),
                        edges=np.asarray(adj.edges, np.int64).reshape(-1, 2), solver=self.name,
                        solver_opts=self.solver_opts(), m_sam=p.m_sam, seed=p.seed, a=p.a, tau_p_m=p.tau_p_m,
                        tau_o=p.tau_o, dup_tol=p.dup_tol, A_diag=list(p.A_diag), base_weight=p.base_weight,
                        yaw_center_rad=float(p.yaw_center_rad), fix_tool_spin=bool(p.fix_tool_spin),
                        neighbour_gap=float(p.neighbour_gap), tilt=float(p.tilt),
                        max_families=family_cap(p.max_families, n))
        labels = np.asarray(cl.labels, np.int64)
        jobs = [(c, np.flatnonzero(labels == c), int(cl.exemplars[c])) for c in range(len(cl.exemplars))]
        results = ctx.map(functools.partial(solve_cluster, setup), jobs, desc="IK per cluster")
        out = assemble(results, N, setup.edges, n, p.tau_p_m, p.tau_o)
        if p.neighbour_rounds > 0 and len(out.exemplar_edges):
            added = seed_from_neighbours(results, out.exemplar_edges, setup, p.neighbour_rounds, ctx)
            out = assemble(results, N, setup.edges, n, p.tau_p_m, p.tau_o)
            out.stats["neighbour_families"] = added
        add_geometry(out, robot, setup.points)
        counts = {REASONS[c]: int((out.removed_reason == c).sum()) for c in range(1, len(REASONS))}
        if len(out.removed) == N:
            raise InputError(no_valid_ik_message(N, counts, robot.d_safe_m if robot.vehicle_clearance_applies else 0.0,
                                                 reach_m))
        ctx.note(f"{len(out.exemplars)} clusters ({len(cl.exemplars)} in), {int(out.n_families.sum())} families, "
                 f"{len(out.removed)} of {N} points removed"
                 + (" (" + ", ".join(f"{n} {why}" for why, n in counts.items() if n) + ")" if len(out.removed) else "")
                 + f", {out.n_components} components "
                 f"({cl.n_components} in); {out.stats['solves']} solves, {out.stats['valid_solves']} valid, "
                 f"{time.perf_counter() - t0:.1f} s")
        return {"ik": out}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        from propcover.plugins.ik.viz import log_ik

        log_ik(outputs["ik"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        ik: IKFamilies = outputs["ik"]
        folder.mkdir(parents=True, exist_ok=True)
        out = folder / "ik_summary.json"
        summary = {
            "clusters": int(len(ik.exemplars)), "components": int(ik.n_components),
            "families_per_cluster": ik.n_families.tolist(),
            "removed": {REASONS[c]: ik.removed[ik.removed_reason == c].tolist() for c in range(1, len(REASONS))},
            "stats": ik.stats,
        }
        out.write_text(json.dumps(summary, indent=1))
        return [out]


_ADVICE = {
    "no_ik": "no configuration within the vehicle and joint limits puts the tool on the point within τ_p and "
             "τ_o: check that the surfaces are where the robot can reach them (scene position and units, robot "
             "base_lower/base_upper, joint limits, tool frame)",
    "clearance": "every solution breaks the vehicle–arm clearance d_safe of eq. (2e): lower the robot's d_safe_m, "
                 "or check the URDF's tool and vehicle frames",
    "no_go": "every solution enters a no-go region: check the scene's no_go regions",
    "collision": "every solution collides with an obstacle (d_O ≤ 0): check the obstacle meshes and the robot's "
                 "collision spheres",
}


def no_valid_ik_message(n_points: int, counts: dict[str, int], d_safe_m: float, reach_m: float) -> str:
    """The error when IK removed every sample point: how many, the commonest reason, what to do.

    A clearance d_safe beyond the tool's reach makes (2e) infeasible inside every solve, so
    the points come out as no_ik, not clearance: then that is what the message says.
    """
    reason, count = max(counts.items(), key=lambda kv: kv[1])
    others = ", ".join(f"{k}: {v}" for k, v in counts.items() if v and k != reason)
    advice = _ADVICE[reason]
    if reason == "no_ik" and d_safe_m >= reach_m:
        advice = (f"the vehicle–arm clearance d_safe = {d_safe_m:g} m of eq. (2e) is more than the tool reaches "
                  f"({reach_m:.2f} m), so (2e) never holds: lower the robot's d_safe_m, or check the URDF's tool "
                  "and vehicle frames")
    return (f"no sample point has a valid IK solution ({n_points} of {n_points} points removed; most often "
            f"{reason}, at {count} point(s){'; ' + others if others else ''}): {advice}")


def tool_reach_m(kin: Any) -> float:
    """An upper bound of the distance from the root link's origin to the tool frame's origin
    over every ξ within the limits [m] (``kin``: a ``robot.kinematics.Kinematics``): the
    triangle inequality along the chain (joint placements, prismatic travel, the tool
    frame's offset)."""
    from propcover.plugins.robot.chain import PRISMATIC

    ch = kin.chain
    reach = float(np.linalg.norm(ch.frame_p[kin.tool_id]))
    for j in ch.ancestors(int(ch.frame_joint[kin.tool_id])):
        reach += float(np.linalg.norm(ch.place_p[j]))
        if ch.kind[j] == PRISMATIC:
            k = int(ch.xi_index[j])
            reach += max(abs(float(kin.lower[k])), abs(float(kin.upper[k])))
    return reach


def check_reach(robot: RobotSpec, points: np.ndarray, tau_p_m: float) -> float:
    """InputError, before any IK solve, when every point is beyond the robot's reach; returns
    the tool's reach [m] (:func:`tool_reach_m`).

    A point farther than the tool's reach (:func:`tool_reach_m`) plus τ_p from every
    position the root link may take (its position limits; the origin for a fixed base) has
    no IK solution. A few such points are left to the IK (removed as no_ik); all of them
    means the scene and the robot do not match, e.g. a surface 50 m away.
    """
    from propcover.plugins.robot.kinematics import Kinematics

    if not len(points):
        raise InputError("there are no sample points to solve IK for")
    kin = Kinematics(robot)
    lo, hi = (kin.lower[:3], kin.upper[:3]) if robot.floating_base else (np.zeros(3), np.zeros(3))
    dist = np.linalg.norm(points - np.clip(points, lo, hi), axis=1)
    reach = tool_reach_m(kin)
    if np.all(dist > reach + tau_p_m):
        where = ("the vehicle's position limits " + f"{np.round(lo, 3).tolist()} … {np.round(hi, 3).tolist()} m"
                 if robot.floating_base else "its base at the origin")
        raise InputError(
            f"no sample point has a valid IK solution: all {len(points)} points are out of the robot's reach, "
            f"{dist.min():.2f} m or more from {where}, while its tool reaches at most {reach:.2f} m from there; "
            "move the surfaces (scene) or widen the robot's base_lower/base_upper")
    return reach


def seed_from_neighbours(results: list, ex_edges: np.ndarray, setup: IKSetup, rounds: int, ctx: Any) -> int:
    """Add families seeded by E_C neighbours' exemplar solutions (``neighbour_families``), in place.

    Why: the Q_sam families of two neighbouring clusters overlap only where the same arm seed
    happens to be valid at both exemplars *and* to propagate to both clusters, so a family that
    covers one cluster often has no close counterpart next door and the HL/LL-GTSP must lift
    the tool. Seeding cluster i with the exemplar solutions ξ_j^ℓ of each neighbour j gives the
    minimal-change continuation of ξ_j^ℓ at i, which f_lin / f_S (eq. 4, 5) can connect. Round r
    seeds only with the families added in round r − 1, so families spread r clusters away.
    Clusters and points are not changed; every added family satisfies the same checks and
    reaches all points of its cluster. Returns the number of families added.
    """
    slots = [(r, q) for r, res in enumerate(results) for q in range(len(res.families))]
    C = len(slots)
    nbrs: list[list[int]] = [[] for _ in range(C)]
    for a, b in np.asarray(ex_edges, np.int64):
        nbrs[int(a)].append(int(b))
        nbrs[int(b)].append(int(a))
    n = len(setup.robot.dof_names)
    fresh = [results[r].families[q][:, 0] for r, q in slots]  # seeds of the next round, per cluster
    total = 0
    for _ in range(rounds):
        jobs = []
        for c, (r, q) in enumerate(slots):
            seeds = [fresh[j] for j in sorted(nbrs[c]) if len(fresh[j])]
            jobs.append((results[r].members[q], results[r].families[q][:, 0],
                         np.concatenate(seeds) if seeds else np.zeros((0, n))))
        new = ctx.map(functools.partial(neighbour_families, setup), jobs, desc="IK neighbour seeds")
        for c, ((r, q), (F, D)) in enumerate(zip(slots, new)):
            res = results[r]
            res.families[q] = np.concatenate([res.families[q], F])
            res.d_O[q] = np.concatenate([res.d_O[q], D])
            res.solves += len(jobs[c][2]) + len(F) * max(len(res.members[q]) - 1, 0)
            fresh[c] = F[:, 0]
            total += len(F)
        if not any(len(f) for f in fresh):
            break
    return total


def assemble(results: list, N: int, edges: np.ndarray, n: int, tau_p: float, tau_o: float) -> IKFamilies:
    """Merge per-cluster results into one IKFamilies; recompute E_C and κ (``connectivity.components``)."""
    configs, point, cluster, family, dO = [], [], [], [], []
    exemplars, n_fam, source = [], [], []
    labels = np.full(N, -1, np.int64)
    removed, reason = [], []
    stats = {"solves": 0, "valid_solves": 0, "duplicates_dropped": 0, "clusters_split": 0, "promotions": 0}
    for res in results:
        stats["solves"] += res.solves
        stats["valid_solves"] += res.valid_solves
        stats["duplicates_dropped"] += res.duplicates
        stats["clusters_split"] += res.splits
        stats["promotions"] += res.promotions
        removed += res.removed
        reason += res.removed_reason
        for ex, mem, F, D in zip(res.exemplars, res.members, res.families, res.d_O):
            c = len(exemplars)
            exemplars.append(ex)
            n_fam.append(F.shape[0])
            source.append(res.source)
            labels[mem] = c
            M, L = F.shape[0], F.shape[1]
            configs.append(F.reshape(M * L, n))
            dO.append(D.reshape(M * L))
            point.append(np.tile(mem, M))
            family.append(np.repeat(np.arange(M), L))
            cluster.append(np.full(M * L, c))
    C = len(exemplars)
    ex_edges, kappa = cluster_graph(labels, edges, C)
    order = np.argsort(removed, kind="stable")
    cat = lambda xs, shape, dt: np.concatenate(xs).astype(dt) if xs else np.zeros(shape, dt)  # noqa: E731
    return IKFamilies(
        configs=cat(configs, (0, n), np.float64), point=cat(point, (0,), np.int64),
        cluster=cat(cluster, (0,), np.int64), family=cat(family, (0,), np.int64), d_O=cat(dO, (0,), np.float64),
        labels=labels, exemplars=np.asarray(exemplars, np.int64), n_families=np.asarray(n_fam, np.int64),
        source_cluster=np.asarray(source, np.int64), exemplar_edges=ex_edges.astype(np.int64), kappa=kappa,
        n_components=int(len(set(kappa.tolist()))), removed=np.asarray(removed, np.int64)[order],
        removed_reason=np.asarray(reason, np.int64)[order], reason_names=list(REASONS),
        tau_p_m=float(tau_p), tau_o=float(tau_o), stats=stats,
        tool_p=np.zeros((0, 3)), tool_n=np.zeros((0, 3)), points=np.zeros((N, 3)),
        ghost_centers=np.zeros((0, 0, 3)), ghost_cluster=np.zeros(0, np.int64), sphere_radius=np.zeros(0),
    )


def add_geometry(ik: IKFamilies, robot: RobotSpec, points: np.ndarray, ghosts_per_exemplar: int = 3) -> None:
    """Fill the logging fields: tool poses of all solutions, ghosts at exemplars, points."""
    from propcover.plugins.robot.kinematics import Kinematics

    kin = Kinematics(robot)
    S = len(robot.sphere_radius)
    if len(ik.configs):
        ik.tool_p, ik.tool_n = kin.tool_pose(ik.configs)
    rows = np.concatenate([np.flatnonzero((ik.cluster == c) & (ik.point == ex))[:ghosts_per_exemplar]
                           for c, ex in enumerate(ik.exemplars)] or [np.zeros(0, np.int64)]).astype(np.int64)
    ik.ghost_centers = kin.sphere_centers(ik.configs[rows]) if len(rows) else np.zeros((0, S, 3))
    ik.ghost_cluster = ik.cluster[rows]
    ik.sphere_radius = np.asarray(robot.sphere_radius, float)
    ik.points = np.asarray(points, float)


@register
class CasadiIpoptIK(_IKStage):
    """Paper-faithful IK: CasADi + IPOPT on the symbolic FK, solver built once per process."""

    name = "casadi_ipopt"
    Params = CasadiIKParams
    description = "IK sampling and propagation with CasADi/IPOPT (paper III-B)"

    def solver_opts(self) -> dict:
        return {"max_iter": self.params.max_iter}


@register
class BatchedDLSIK(_IKStage):
    """Fast IK: batched damped least squares over all seeds/targets of a cluster at once."""

    name = "batched_dls"
    Params = DLSIKParams
    description = "IK sampling and propagation with vectorised damped least squares"

    def solver_opts(self) -> dict:
        p = self.params
        return {"iters": p.iters, "polish_iters": p.polish_iters, "damping": p.damping,
                "null_gain": p.null_gain, "max_step": p.max_step}
