"""IK throughput and agreement: ik/casadi_ipopt's solver (IPOPT) vs ik/batched_dls's (batched DLS).

Scene: the UVMS in front of a ball obstacle (radius 0.5 m, centre x = 1.5 m) with targets
on the cap facing the robot, normals up to 40° from −x. Both solvers get the same seeds (Q_sam + vehicle seed)
and are judged by the same IKValidator ((2b)–(2e), no-go, d_O > 0). Prints a Markdown
table: solves per second for exemplar sampling and for propagation (warm start from a
neighbour's solution), and agreement per target and per solve.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: BLAS threads only add overhead

import time  # noqa: E402
from types import SimpleNamespace  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from propcover.plugins.collision.checker import CollisionChecker  # noqa: E402
from propcover.plugins.collision.model import make_model  # noqa: E402
from propcover.plugins.ik.artifacts import OK  # noqa: E402
from propcover.plugins.ik.problem import IKValidator, vehicle_seed  # noqa: E402
from propcover.plugins.ik.propagate import q_samples  # noqa: E402
from propcover.plugins.ik.solvers import CasadiIKSolver, DLSIKSolver  # noqa: E402
from propcover.plugins.robot.kinematics import Kinematics  # noqa: E402
from propcover.plugins.robot.uvms import UVMSParams, build_uvms_spec  # noqa: E402
from propcover.plugins.scene.artifacts import ObstacleSet  # noqa: E402


def setup(targets: int, seed: int = 0):
    ball = trimesh.creation.icosphere(subdivisions=4, radius=0.5)
    ball.apply_translation([1.5, 0.0, 0.0])
    obs = ObstacleSet(names=["ball"], vertices=[np.asarray(ball.vertices, float)],
                      faces=[np.asarray(ball.faces, np.int64)], no_go=[])
    gp = SimpleNamespace(occupancy_rays=3, bounds_min=[-1.5, -1.5, -1.5], bounds_max=[1.5, 1.5, 1.5], padding_m=0.0,
                         spacing_m=0.04, max_nodes=10_000_000, validation_points=100, seed=0,
                         motion_step_m=0.02, motion_min_step_m=0.0025)
    robot = build_uvms_spec(UVMSParams())
    kin = Kinematics(robot)
    checker = CollisionChecker(make_model(obs, "sdf_grid", gp), robot, kinematics=kin)
    rng = np.random.default_rng(seed)
    tilt = rng.uniform(0, np.deg2rad(40), targets)
    az = rng.uniform(0, 2 * np.pi, targets)
    N = np.c_[-np.cos(tilt), np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az)]
    P = np.array([1.5, 0.0, 0.0]) + 0.5 * N
    return robot, kin, IKValidator(checker, 0.005, 0.2), P, N


def main(targets: int = 30, seeds: int = 20) -> None:
    robot, kin, val, P0, N0 = setup(targets)
    Q = q_samples(robot, seeds, 0)
    P, N = np.repeat(P0, seeds, axis=0), np.repeat(N0, seeds, axis=0)
    X0 = vehicle_seed(kin, np.tile(Q, (targets, 1)), P, N)
    W = np.tile(np.r_[[1e-3] * 6, [1.0] * 4], (len(P), 1))
    ipopt, dls = CasadiIKSolver.cached(kin), DLSIKSolver(kin)
    rows, ok = [], {}
    for name, solver in (("casadi_ipopt", ipopt), ("batched_dls", dls)):
        t = time.perf_counter()
        X = solver.solve(P, N, X0, X0, W)
        dt = time.perf_counter() - t
        v = val.check(X, P, N)
        ok[name] = v.code == OK
        ok[name + "_codes"] = np.bincount(v.code, minlength=5)
        ok[name + "_X"] = X
        rows.append((name, "exemplar sampling", len(P), len(P) / dt, ok[name].mean()))
    # propagation: from each valid IPOPT exemplar solution to a target 5 cm away on the ball
    src = np.flatnonzero(ok["casadi_ipopt"])
    Xs = ok["casadi_ipopt_X"][src]
    rng = np.random.default_rng(1)
    t = np.cross(N[src], rng.normal(size=(len(src), 3)))
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    Np = np.cos(0.1) * N[src] + np.sin(0.1) * t  # 0.1 rad on a 0.5 m ball = 5 cm
    Pp = np.array([1.5, 0.0, 0.0]) + 0.5 * Np
    Wp = np.ones((len(src), kin.n))
    prop = {}
    for name, solver in (("casadi_ipopt", ipopt), ("batched_dls", dls)):
        t = time.perf_counter()
        X = solver.solve(Pp, Np, Xs, Xs, Wp)
        dt = time.perf_counter() - t
        prop[name] = val.check(X, Pp, Np).code == OK
        rows.append((name, "propagation (5 cm)", len(Pp), len(Pp) / dt, prop[name].mean()))
    per_target = {k: ok[k].reshape(targets, seeds).any(axis=1) for k in ("casadi_ipopt", "batched_dls")}
    both_t = per_target["casadi_ipopt"]
    agree_t = (per_target["batched_dls"] & both_t).sum() / max(1, both_t.sum())
    agree_s = (ok["batched_dls"] & ok["casadi_ipopt"]).sum() / max(1, ok["casadi_ipopt"].sum())
    agree_p = (prop["batched_dls"] & prop["casadi_ipopt"]).sum() / max(1, prop["casadi_ipopt"].sum())
    print(f"| solver | task | solves | solves/s | valid fraction |")
    print("|---|---|---:|---:|---:|")
    for name, task, count, rate, frac in rows:
        print(f"| {name} | {task} | {count} | {rate:,.0f} | {frac:.3f} |")
    print()
    print("| agreement: batched_dls valid where casadi_ipopt valid | fraction |")
    print("|---|---:|")
    print(f"| targets (any of {seeds} seeds) | {agree_t:.3f} ({int(both_t.sum())} targets) |")
    print(f"| exemplar solves (same seed) | {agree_s:.3f} |")
    print(f"| propagation solves | {agree_p:.3f} |")
    from propcover.plugins.ik.artifacts import REASONS

    print()
    print("| solver | " + " | ".join(REASONS) + " |")
    print("|---|" + "---:|" * len(REASONS))
    for name in ("casadi_ipopt", "batched_dls"):
        print(f"| {name} (exemplar solves) | " + " | ".join(str(c) for c in ok[name + "_codes"]) + " |")


if __name__ == "__main__":
    main()
