"""verify/default: check a trajectory independently of the planner that made it.

The stage always produces a :class:`VerifyReport` (``passed`` may be False, so a failed
run can still be logged and inspected); :func:`require_passed` raises VerificationError
naming every failed check and its worst value, and the runner calls it after logging.

Checks (``checks.py`` for the sampling rules), all on what the trajectory states:
  position, velocity, acceleration   per DOF, at the knots, on the exact extrema of the
                                     cubic Hermite interpolant and on the uniform samples
                                     (the exported CSV/MCAP data); tolerance ``rel_tol``
  consistency                        positions and velocities are reachable within the
                                     acceleration limits (trapezoid bound)
  jerk                               only when the trajectory declares a jerk limit (``jerk_max``,
                                     a jerk-limited planner): the Hermite interpolant's exact jerk
                                     per interval and across each knot, and Δξ̈/Δt of the knots and
                                     uniform samples (``checks.jerk_check``); against the robot's
                                     jerk_max (the trajectory's if the robot states none)
  time                               t starts at 0 and strictly increases
  collision_exact                    the exported robot's URDF collision bodies (pinocchio
                                     GeometryModel, coal shapes) keep an exact distance > d_min_m
                                     (coal) from every obstacle mesh, on the Hermite interpolant
                                     resampled to tool steps ≤ ``exact_max_step_m`` and joint
                                     steps ≤ ``exact_max_joint_step_rad`` (``exact.py``)
  surface_exact                      the same bodies keep > d_min_m from the surfaces being
                                     cleaned (only the contact face, which is not a body, touches)
  tool_body_margin                   the tool link's bodies (the tool behind its contact face)
                                     keep ≥ ``tool_margin_m`` from every mesh
  no_go                              the same bodies outside every no-go region (coal: box /
                                     half-space solids)
  self_collision                     every two bodies on non-adjacent links (not an SRDF / disabled
                                     pair, not touching at home) keep an exact distance > 0 (coal)
  clearance                          eq. (2e) σ_v·(k_t − η_p) ≥ d_safe (floating base only)
  contact_position, contact_orientation
                                     on contact intervals: ‖k_t − closest pressed-face point‖ ≤ τ_p
                                     and |σ_t·n + 1| ≤ τ_o with n the surface normal there; the
                                     closest point on the face the tool presses (face normal
                                     opposing σ_t), not a point on the far face of a thin
                                     blade edge (``surface.py``)

The planner's own model (collision spheres against the SDF, ``CollisionChecker``) is not part
of the verdict: its minimum is reported as ``min_sphere_distance_cm``.

Metrics (``metrics.py``): the paper's Table I quantities plus lift-offs, components and the
area fraction under the tool disk; ``verified`` is the report's verdict. Exports
``metrics.json``, ``verification.json``, ``tool_path.csv`` (t [s], x, y, z [m] of k_t,
contact 0/1 at the playback rate) and ``plots/verify_tool_path.png``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import InputError, VerificationError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.assembly.artifacts import CSpacePath
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.robot.artifacts import RobotSpec
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.verify.artifacts import VerifyReport
from propcover.plugins.verify.checks import (Check, FineSamples, consistency_check, fine_samples, hermite_extrema,
                                             jerk_check, limit_check, position_check)
from propcover.plugins.verify.exact import ExactChecker, ExactReport, Mesh, PairMin, RobotBodies, check_trajectory
from propcover.plugins.verify.metrics import area_coverage, table_metrics
from propcover.contact.surface import SurfaceDistance


@dataclass
class VerifyParams:
    rate_hz: float = param(20.0, gt=0.0, help="fine resampling rate of the Hermite interpolant [Hz]")
    rel_tol: float = param(0.005, ge=0.0, lt=0.1,
                           help="tolerance on velocity/acceleration limits and consistency (relative)")
    pos_tol: float = param(1e-6, ge=0.0, help="tolerance on position limits [m|rad]")
    tau_p_m: float = param(0.005, gt=0.0, link="paper.tau_p_m", help="τ_p: max tool distance from the surface on contact [m]")
    tau_o: float = param(0.2, gt=0.0, link="paper.tau_o", help="τ_o: max |σ_t·n + 1| on contact")
    crease_angle_deg: float = param(60.0, gt=0.0, le=180.0,
                                    help="surface normals are smoothed only over faces within this angle "
                                         "(keeps the two faces of a thin blade edge apart; 180 = plain vertex normals)")
    edge_tol_m: float = param(2e-4, ge=0.0, help="faces this close to the contact point span its normal cone "
                                                 "(a sharp edge) for the orientation check [m]")
    d_min_m: float = param(0.0, help="required clearance of every exported collision body: distance > d_min_m [m] "
                                     "(paper: 0)")
    tool_margin_m: float = param(0.001, ge=0.0, help="required clearance of the tool body behind its contact face "
                                                     "from every mesh [m]")
    exact_max_step_m: float = param(0.002, gt=0.0, help="largest tool (and base) step between exactly checked "
                                                        "configurations [m]")
    exact_max_joint_step_rad: float = param(0.005, gt=0.0, help="largest joint step between exactly checked "
                                                                "configurations [rad]")
    exact_band_m: float = param(0.05, gt=0.0, help="body–mesh pairs whose bounding-sphere bound is below this are "
                                                   "measured exactly (the minimum is exact when below it) [m]")
    check_uniform: bool = param(True, help="also check the uniformly resampled copy (the exported samples)")
    playback_rate_hz: float = param(5.0, gt=0.0, help="rate of the tool/sphere playback kept in the report [Hz]")
    sharp_turn_deg: float = param(30.0, gt=0.0, lt=180.0, help="sharp-turn threshold of Table I [deg]")
    min_turn_step_m: float = param(1e-3, ge=0.0, help="tool steps shorter than this are skipped for turns [m]")
    coverage_samples: int = param(20_000, ge=0, help="area-uniform surface points for area_coverage "
                                                     "(standard error ≤ 0.5/√n; 0 = skip)")
    coverage_depth_m: float = param(0.01, gt=0.0, help="a surface point is under the disk when within this of "
                                                       "the disk plane along σ_t (τ_p + the surface's sag) [m]")
    coverage_seed: int = param(0, help="seed of the area_coverage surface samples")
    chunk: int = param(4096, ge=1, semantic=False, help="configurations per batched collision query")


def _check(name: str, passed: bool, value: float, limit: float | None, time_s: float | None, where: Any,
           unit: str, samples: int, rule: str) -> Check:
    return Check(name, bool(passed), float(value), limit, None if time_s is None else float(time_s), where, unit,
                 int(samples), rule)


def require_passed(report: VerifyReport) -> None:
    """Raise VerificationError if ``report`` failed, naming each failed check and its worst value."""
    if report.passed:
        return
    parts = []
    for c in report.checks:
        if not c["passed"]:
            at = f" at t = {c['time_s']:.3f} s" if c.get("time_s") is not None else ""
            where = f" ({c['where']})" if c.get("where") else ""
            lim = f", limit {c['limit']:.6g}" if c.get("limit") is not None else ""
            parts.append(f"{c['name']}: worst {c['value']:.6g}{lim}{where}{at}")
    raise VerificationError("trajectory failed verification: " + "; ".join(parts))


# ---- time and limits ---------------------------------------------------------------------

def time_check(traj: Trajectory) -> Check:
    """t starts at 0 and strictly increases."""
    dt = np.diff(traj.t)
    bad_t = (not np.all(np.isfinite(traj.t))) or abs(float(traj.t[0])) > 1e-12 or np.any(dt <= 0)
    k_t = int(np.argmin(dt)) if len(dt) else 0
    return _check("time", not bad_t, float(dt.min()) if len(dt) else 0.0, 0.0, float(traj.t[k_t]), "knots",
                  "s (smallest Δt)", len(traj.t), "t_0 = 0 and Δt_i > 0")


def _stack(sets: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate (values (K, n), times (K,) or (K, n)) into per-element times."""
    vals = np.concatenate([v for v, _ in sets])
    tt = np.concatenate([np.broadcast_to(t[:, None], v.shape) if np.ndim(t) == 1 else t for v, t in sets])
    return vals, tt


def limit_checks(traj: Trajectory, fine: FineSamples, robot: RobotSpec, p: VerifyParams) -> list[Check]:
    """Position, velocity and acceleration limits per DOF at the knots, on the Hermite
    interpolant (samples for positions, exact extrema for ξ̇, ξ̈) and on the uniform samples;
    then the consistency of positions and velocities with the acceleration limits."""
    names = list(robot.dof_names)
    lo, hi = np.asarray(robot.pos_lower, float), np.asarray(robot.pos_upper, float)
    vmax, amax = np.asarray(robot.vel_max, float), np.asarray(robot.acc_max, float)
    v_ext, v_t, a_ext, a_t = hermite_extrema(traj)
    pos_sets = [(traj.xi, traj.t), (fine.xi, fine.t)]
    vel_sets = [(traj.xi_dot, traj.t), (v_ext, v_t)]
    acc_sets = [(traj.xi_ddot, traj.t), (a_ext, a_t)]
    if p.check_uniform:
        pos_sets.append((traj.xi_u, traj.t_u))
        vel_sets.append((traj.xi_dot_u, traj.t_u))
        acc_sets.append((traj.xi_ddot_u, traj.t_u))
    P, Pt = _stack(pos_sets)
    out = [position_check(P, Pt[:, 0], lo, hi, names, p.pos_tol)]
    for name, sets, lim, unit in (("velocity", vel_sets, vmax, "m/s|rad/s"),
                                  ("acceleration", acc_sets, amax, "m/s²|rad/s²")):
        vals, tt = _stack(sets)
        out.append(limit_check(name, vals, tt, lim, names, p.rel_tol, unit))
    out.append(consistency_check(traj, amax, p.rel_tol))
    if traj.jerk_max is not None:
        out.append(jerk_check(traj, jerk_limit(traj, robot), p.rel_tol, p.check_uniform))
    return out


def jerk_limit(traj: Trajectory, robot: RobotSpec) -> np.ndarray | None:
    """The jerk limit to check against: the robot's, else the one the trajectory declares."""
    lim = robot.jerk_max if robot.jerk_max is not None else traj.jerk_max
    return None if lim is None else np.asarray(lim, dtype=float)


# ---- exact distances of the exported bodies ------------------------------------------------

def _exact_item(item: tuple) -> ExactReport:
    """One :func:`check_trajectory` in a worker: the checker is built there (coal's meshes do
    not pickle), from the robot, the meshes and the no-go regions."""
    robot, meshes, no_go, t, X, V, args = item
    bodies = RobotBodies(robot.urdf, robot.dof_names, robot.floating_base, robot.tool_frame)
    disabled = list(robot.self_disabled or [])
    return check_trajectory(ExactChecker(bodies, meshes, no_go, self_disabled=disabled), t, X, V, *args)


def exact_report(robot: RobotSpec, model: CollisionModel, surfaces: SurfaceSet, traj: Trajectory,
                 p: VerifyParams, ctx: Any = None) -> ExactReport:
    """Exact distances of the robot's URDF bodies to the obstacle and surface meshes and the
    no-go regions, on the densely resampled trajectory (``exact.py``): the Hermite interpolant
    of the knots and, with ``check_uniform``, of the exported uniform samples (trajectory.csv).
    With a stage context the two run side by side over its pool; each is one sequential check
    either way, merged in the same order, so the report is the same."""
    surface = model.is_surface or [False] * len(model.obstacle_names)  # the surfaces come below, by their names
    meshes = [Mesh(n, v, f, "obstacle", w) for n, v, f, w, s in zip(model.obstacle_names, model.vertices,
                                                                     model.faces, model.watertight, surface) if not s]
    meshes += [Mesh(n, v, f, "surface") for n, v, f in zip(surfaces.names, surfaces.vertices, surfaces.faces)]
    args = (p.exact_max_step_m, p.exact_max_joint_step_rad, p.exact_band_m)
    items = [(robot, meshes, list(model.no_go), traj.t, traj.xi, traj.xi_dot, args)]
    if p.check_uniform:
        items.append((robot, meshes, list(model.no_go), traj.t_u, traj.xi_u, traj.xi_dot_u, args))
    reps = ctx.map(_exact_item, items, desc="exact distances") if ctx is not None else [_exact_item(i) for i in items]
    rep = reps[0]
    for other in reps[1:]:
        rep = rep.merged(other)
    return rep


def _pair_check(name: str, pair: PairMin | None, limit: float, strict: bool, samples: int, rule: str,
                band_m: float) -> Check:
    if pair is None:  # no such pair (e.g. a scene without obstacle meshes): nothing to be closer than the band
        return _check(name, True, band_m, limit, None, "no pair of this kind", "m", samples, rule)
    ok = pair.distance_m > limit if strict else pair.distance_m >= limit
    return _check(name, ok, pair.distance_m, limit, pair.time_s, f"{pair.body} ({pair.link}) to {pair.mesh}", "m",
                  samples, rule)


def _tool_pair(rep: ExactReport, tool_link: str) -> PairMin | None:
    """The closest pair of the tool link's bodies to any mesh (pairs are sorted by distance)."""
    return next((q for q in rep.pairs if q.link == tool_link and q.role in ("obstacle", "surface")), None)


def exact_checks(rep: ExactReport, tool_link: str, p: VerifyParams) -> list[Check]:
    """collision_exact, surface_exact, tool_body_margin and no_go from the exact report (the
    closest pair named in ``where``)."""
    res = (f"tool steps ≤ {1000 * rep.max_tool_step_m:g} mm, joint steps ≤ {1000 * rep.max_joint_step:g} mrad; "
           f"{rep.pairs_measured} exact (coal) distances")
    return [
        _pair_check("collision_exact", rep.closest("obstacle"), p.d_min_m, True, rep.samples,
                    f"every URDF collision body > d_min_m from every obstacle mesh ({res})", rep.band_m),
        _pair_check("surface_exact", rep.closest("surface"), p.d_min_m, True, rep.samples,
                    f"every URDF collision body > d_min_m from every surface being cleaned ({res})", rep.band_m),
        _pair_check("tool_body_margin", _tool_pair(rep, tool_link), p.tool_margin_m, False, rep.samples,
                    f"the tool body behind its contact face ≥ tool_margin_m from every mesh ({res})", rep.band_m),
        _pair_check("no_go", rep.closest("no_go"), 0.0, True, rep.samples,
                    f"every URDF collision body outside every no-go region ({res})", rep.band_m),
        _pair_check("self_collision", rep.closest("self"), 0.0, True, rep.samples,
                    f"every two URDF collision bodies on non-adjacent links, not a disabled pair, apart ({res})", rep.band_m),
    ]


def distance_metrics(rep: ExactReport, tool_link: str, min_sphere_m: float) -> dict:
    """Exact minimum distances [cm] of the exported bodies (and the planner's sphere model's)."""
    def cm(pair: PairMin | None) -> float | None:  # None: no such pair (a scene without obstacle meshes)
        return 100.0 * pair.distance_m if pair is not None else None

    return {
        "min_obstacle_distance_cm": cm(rep.closest("obstacle")),
        "min_surface_distance_cm": cm(rep.closest("surface")),
        "min_tool_body_distance_cm": cm(_tool_pair(rep, tool_link)),
        "min_self_distance_cm": cm(rep.closest("self")),
        "min_sphere_distance_cm": 100.0 * float(min_sphere_m),
    }


# ---- the checked configurations: clearance, contact, the planner's spheres -----------------

@dataclass
class CheckedSamples:
    """The configurations the model-based checks run on: the Hermite samples, then (with
    ``check_uniform``) the exported uniform samples; (K,) times, contact flags and sources,
    (K, 3) tool position k_t and axis σ_t, and per sample the planner's sphere distance and
    the clearance of eq. (2e) (inf on a fixed base)."""

    xi: np.ndarray
    t: np.ndarray
    contact: np.ndarray
    source: np.ndarray  # 0 = Hermite, 1 = uniform
    n_fine: int  # the first n_fine samples are the Hermite ones
    tool_p: np.ndarray
    tool_n: np.ndarray
    d_sphere: np.ndarray  # [m] min over spheres of f_SDF − radius (the planner's model)
    clearance: np.ndarray  # [m]


SOURCE_NAMES = ("hermite", "uniform")


def checked_samples(traj: Trajectory, fine: FineSamples, interval_contact: np.ndarray, robot: RobotSpec,
                    kin: Any, ck: Any, p: VerifyParams) -> CheckedSamples:
    """Tool poses, sphere distances and clearances of every checked configuration, in chunks."""
    X, T, C = [fine.xi], [fine.t], [interval_contact[fine.interval]]
    src = [np.zeros(len(fine.t), dtype=np.int8)]
    if p.check_uniform:
        X.append(traj.xi_u)
        T.append(traj.t_u)
        C.append(traj.contact_u.astype(bool))
        src.append(np.ones(len(traj.t_u), dtype=np.int8))
    X = np.concatenate(X)
    K = len(X)
    d_sphere = np.full(K, np.inf)
    clear = np.full(K, np.inf)
    tool_p = np.empty((K, 3))
    tool_n = np.empty((K, 3))
    for a in range(0, K, p.chunk):
        b = min(a + p.chunk, K)
        d_sphere[a:b] = ck.d_O(X[a:b])
        tool_p[a:b], tool_n[a:b] = kin.tool_pose(X[a:b])
        if robot.floating_base:
            clear[a:b] = kin.clearance(X[a:b])
    return CheckedSamples(xi=X, t=np.concatenate(T), contact=np.concatenate(C), source=np.concatenate(src),
                          n_fine=len(fine.t), tool_p=tool_p, tool_n=tool_n, d_sphere=d_sphere, clearance=clear)


def clearance_check(s: CheckedSamples, robot: RobotSpec, p: VerifyParams) -> Check:
    """Eq. (2e) σ_v·(k_t − η_p) ≥ d_safe on every checked configuration (floating base only)."""
    kc = int(np.argmin(s.clearance))
    return _check("clearance", s.clearance[kc] >= robot.d_safe_m - p.pos_tol, float(s.clearance[kc]),
                  float(robot.d_safe_m), s.t[kc], SOURCE_NAMES[s.source[kc]], "m", len(s.t),
                  "eq. (2e): σ_v·(k_t − η_p) ≥ d_safe")


@dataclass
class ContactPoses:
    """The tool on contact: the checked samples of contact intervals, then the contact knots
    themselves (incl. single-configuration contact segments); (K, 3) k_t and σ_t, (K,) times,
    and which rows are Hermite samples or knots (the area coverage leaves out the uniform copy)."""

    p: np.ndarray
    n: np.ndarray
    t: np.ndarray
    hermite: np.ndarray  # (K,) bool


def contact_poses(s: CheckedSamples, traj: Trajectory, kin: Any) -> ContactPoses:
    """:class:`ContactPoses` of the checked samples and the knots."""
    ci = np.flatnonzero(s.contact)
    kc_idx = np.flatnonzero(traj.contact.astype(bool))
    kp, kn = kin.tool_pose(traj.xi[kc_idx])
    return ContactPoses(p=np.concatenate([s.tool_p[ci], np.asarray(kp).reshape(-1, 3)]),
                        n=np.concatenate([s.tool_n[ci], np.asarray(kn).reshape(-1, 3)]),
                        t=np.concatenate([s.t[ci], traj.t[kc_idx]]),
                        hermite=np.concatenate([ci < s.n_fine, np.ones(len(kc_idx), dtype=bool)]))


def contact_checks(c: ContactPoses, surfaces: SurfaceSet, p: VerifyParams) -> list[Check]:
    """contact_position and contact_orientation on contact: the distance to the face the tool
    presses and the orientation against its normal (its normal cone on a sharp edge), never
    the far face of a thin blade (``contact/surface.py``)."""
    pc, nc, Tc = c.p, c.n, c.t
    if not len(pc):
        return [_check(nm, True, 0.0, None, None, "no contact samples", "-", 0, "nothing to check")
                for nm in ("contact_position", "contact_orientation")]
    surf = SurfaceDistance(surfaces, crease_angle_deg=p.crease_angle_deg)
    dist, orient = surf.orientation_error(pc, nc, edge_tol_m=p.edge_tol_m, max_only=True)
    kd, ko = int(np.argmax(dist)), int(np.argmax(orient))
    return [
        _check("contact_position", dist[kd] <= p.tau_p_m, float(dist[kd]), p.tau_p_m, Tc[kd], "contact", "m", len(pc),
               "‖k_t(ξ) − closest point on the pressed face (face normal opposing σ_t)‖ ≤ τ_p on contact"),
        _check("contact_orientation", orient[ko] <= p.tau_o, float(orient[ko]), p.tau_o, Tc[ko], "contact", "-",
               len(pc), f"|σ_t(ξ)·n + 1| ≤ τ_o on contact, n the pressed face's normal (crease "
                        f"{p.crease_angle_deg:g}°; on an edge the nearest unit vector of the normal cone of faces "
                        f"within {p.edge_tol_m:g} m)"),
    ]


# ---- metrics and playback ------------------------------------------------------------------

def run_metrics(path: CSpacePath, traj: Trajectory, fine: FineSamples, interval_contact: np.ndarray,
                s: CheckedSamples, contact: ContactPoses, exact: ExactReport, checks: list[Check], robot: RobotSpec,
                surfaces: SurfaceSet, kin: Any, p: VerifyParams) -> dict:
    """metrics.json: Table I (``metrics.py``), the exact distances, the limit ratios and the
    area under the disk on contact (the Hermite samples of contact intervals and the knots)."""
    fk_rows = kin.tool_pose(np.asarray(path.xi, float))[0].reshape(-1, 3)
    nf = s.n_fine
    metrics = table_metrics(path, fk_rows, s.tool_p[:nf], fine.t, interval_contact[fine.interval[1:]],
                            traj.duration_s, p.sharp_turn_deg, p.min_turn_step_m)
    metrics.update(distance_metrics(exact, robot.tool_frame, float(s.d_sphere.min())))
    by_name = {c.name: c for c in checks}
    metrics["max_velocity_ratio"] = by_name["velocity"].ratio
    metrics["max_acceleration_ratio"] = by_name["acceleration"].ratio
    # jerk: checked only for a jerk-limited plan, reported for any plan when a limit is known
    jl = jerk_limit(traj, robot)
    metrics["max_jerk_ratio"] = (by_name["jerk"].ratio if "jerk" in by_name else
                                 None if jl is None else jerk_check(traj, jl, p.rel_tol, p.check_uniform).ratio)
    metrics["method"] = traj.method
    h = contact.hermite
    metrics["area_coverage"] = area_coverage(surfaces, contact.p[h], contact.n[h], float(robot.tool_radius_m), p.coverage_depth_m,
                                             p.coverage_samples, p.coverage_seed)
    return metrics


@register
class DefaultVerify(Stage):
    """Independent verification of limits, collisions, no-go regions and surface contact."""

    family = "verify"
    name = "default"
    version = "5"
    Params = VerifyParams
    inputs = {"trajectory": Trajectory, "path": CSpacePath, "robot": RobotSpec, "collision": CollisionModel,
              "surfaces": SurfaceSet}
    outputs = {"report": VerifyReport}
    description = "never trusts the planner: limits, exact distances of the URDF bodies, no-go, contact, Table I"

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        from propcover.plugins.collision.checker import CollisionChecker
        from propcover.plugins.robot.kinematics import Kinematics

        p = self.params
        traj: Trajectory = inputs["trajectory"]
        path: CSpacePath = inputs["path"]
        robot: RobotSpec = inputs["robot"]
        model: CollisionModel = inputs["collision"]
        surfaces: SurfaceSet = inputs["surfaces"]
        if list(traj.dof_names) != list(robot.dof_names) or list(path.dof_names) != list(robot.dof_names):
            raise InputError(f"trajectory DOFs {list(traj.dof_names)}, path DOFs {list(path.dof_names)} and robot "
                             f"DOFs {list(robot.dof_names)} must be the same")
        fine = fine_samples(traj, p.rate_hz)
        checks = [time_check(traj), *limit_checks(traj, fine, robot, p)]

        kin = Kinematics(robot)
        seg_kind = list(path.segment_kind)
        interval_contact = np.array([seg_kind[int(s)] == "contact" for s in traj.segment[:-1]], dtype=bool)
        samples = checked_samples(traj, fine, interval_contact, robot, kin,
                                  CollisionChecker(model, robot, kinematics=kin), p)
        exact = exact_report(robot, model, surfaces, traj, p, ctx)
        checks += exact_checks(exact, robot.tool_frame, p)
        if robot.vehicle_clearance_applies:
            checks.append(clearance_check(samples, robot, p))
        contact = contact_poses(samples, traj, kin)
        checks += contact_checks(contact, surfaces, p)

        metrics = run_metrics(path, traj, fine, interval_contact, samples, contact, exact, checks, robot, surfaces,
                              kin, p)
        failed = [c.name for c in checks if not c.passed]
        metrics["verified"] = not failed
        step = max(int(round(traj.rate_hz / p.playback_rate_hz)), 1)
        pb = np.arange(0, len(traj.t_u), step)
        if pb[-1] != len(traj.t_u) - 1:
            pb = np.append(pb, len(traj.t_u) - 1)
        pb_p, pb_n = kin.tool_pose(traj.xi_u[pb])
        report = VerifyReport(
            passed=not failed, failed=failed, checks=[c.as_dict() for c in checks], exact=exact.to_json(),
            metrics=metrics, tool_t=traj.t_u[pb].copy(), tool_p=np.asarray(pb_p).reshape(-1, 3),
            tool_axis=np.asarray(pb_n).reshape(-1, 3), tool_contact=traj.contact_u[pb].astype(np.int8),
            sphere_centers=kin.sphere_centers(traj.xi_u[pb]), sphere_radius=np.asarray(robot.sphere_radius, float))
        def cm(key: str) -> str:
            return "–" if metrics.get(key) is None else f"{metrics[key]:.2f} cm"

        ctx.note("verification " + ("passed" if report.passed else f"FAILED: {', '.join(failed)}")
                 + f"; exact distance of the robot's bodies {cm('min_obstacle_distance_cm')} to obstacles, "
                 f"{cm('min_surface_distance_cm')} to the surfaces, tool body {cm('min_tool_body_distance_cm')}, "
                 f"to itself {cm('min_self_distance_cm')} ({exact.samples} configurations); "
                 f"planner's spheres {cm('min_sphere_distance_cm')}")
        return {"report": report}

    def check(self, outputs: dict[str, Any]) -> None:
        """Runner hook (before anything is exported): a failed report fails the run."""
        require_passed(outputs["report"])

    def finish(self, outputs: dict[str, Any], folder: Path, run: Any) -> str | None:
        """Add the run's ``computation_time_s`` and ``wall_time_s`` to metrics.json (only the
        runner knows them) and return the metrics, one line each, for the terminal."""
        from propcover.core.artifacts import atomic_write_bytes
        from propcover.plugins.verify.metrics import summary_lines

        path = Path(folder) / "metrics.json"
        if not path.is_file():
            return None
        doc = json.loads(path.read_text())
        doc["computation_time_s"] = float(run.computation_time_s)
        doc["wall_time_s"] = float(run.wall_time_s)
        atomic_write_bytes(path, (json.dumps(doc, indent=2) + "\n").encode())
        return "\n".join([f"metrics of the run ({path}):", *summary_lines(doc)])

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        from propcover.export.rerun_playback import log_playback

        r: VerifyReport = outputs["report"]
        log_playback(rec, f"{path}/playback", r.tool_t, r.tool_p, r.tool_axis, r.tool_contact, r.sphere_centers,
                     r.sphere_radius)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        from propcover.export.trajectory import plot_tool_path, scene_outlines

        r: VerifyReport = outputs["report"]
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        m = folder / "metrics.json"
        m.write_text(json.dumps(r.metrics, indent=2) + "\n")
        v = folder / "verification.json"
        v.write_text(json.dumps({"passed": r.passed, "failed": r.failed, "checks": r.checks,
                                 "exact": r.exact}, indent=2) + "\n")
        tp = folder / "tool_path.csv"
        rows = np.column_stack([r.tool_t, r.tool_p, r.tool_contact.astype(int)])
        np.savetxt(tp, rows, delimiter=",", header="t,x,y,z,contact", comments="",
                   fmt=["%.4f", "%.6f", "%.6f", "%.6f", "%d"])
        title = ("tool path of the trajectory at the playback rate (" + ("verified" if r.passed else "FAILED verification")
                 + ")")
        png = plot_tool_path(r.tool_p, r.tool_contact, folder / "plots" / "verify_tool_path.png", title=title,
                             outlines=scene_outlines(folder))
        return [m, v, tp, png]
