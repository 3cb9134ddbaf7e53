"""Lift-off planner timings on the default scene with the UVMS: RRT-Connect call times (for
the planners' budget of states checked) and validity checks per second, the straight-line-first ablation, and the assembly's
shortening of lift-off paths (``motion.shorten``: partial shortcuts on tool travel).

Queries: pairs of random valid configurations around the propeller, half of them on
opposite sides of the rudder (the vehicle must go around it). Prints a Markdown table.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.core.registry import REGISTRY  # noqa: E402
from propcover.core.testing import run_stage  # noqa: E402
from propcover.plugins.collision.checker import CollisionChecker  # noqa: E402
from propcover.plugins.collision.model import make_model  # noqa: E402
from propcover.plugins.collision.sdf_grid import SdfGridParams  # noqa: E402
from propcover.plugins.liftoff import make_planner  # noqa: E402


def valid_configs(ck: CollisionChecker, rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """``k`` random valid configurations with the vehicle position in the box [lo, hi]."""
    out = []
    while sum(len(o) for o in out) < k:
        X = rng.uniform(ck.robot.pos_lower, ck.robot.pos_upper, size=(5000, ck.n))
        X[:, 3:5] *= 0.3  # modest roll/pitch
        X[:, :3] = rng.uniform(lo, hi, size=(5000, 3))
        out.append(X[ck.valid(X)])
    return np.concatenate(out)[:k]


def main(queries: int = 8, max_states_checked: int = 200_000) -> None:
    try:
        obstacles = run_stage(REGISTRY.get("scene", "bseries_rudder"), {}, {})["obstacles"]
        scene_name = "scene/bseries_rudder (default)"
    except Exception as exc:  # noqa: BLE001 - say so in the table
        from bench_collision import fallback_scene

        obstacles, scene_name = fallback_scene(), f"box fallback ({type(exc).__name__})"
    robot = run_stage(REGISTRY.get("robot", "uvms"), {}, {"surfaces": SurfaceSet.empty()})["robot"]
    model = make_model(obstacles, "sdf_grid", SdfGridParams())
    ck = CollisionChecker(model, robot)
    rng = np.random.default_rng(0)
    left = valid_configs(ck, rng, np.array([0.5, -1.2, -0.6]), np.array([1.4, -0.5, 0.4]), queries)
    right = valid_configs(ck, rng, np.array([0.5, 0.5, -0.6]), np.array([1.4, 1.2, 0.4]), queries)
    near = valid_configs(ck, rng, np.array([-0.3, -1.2, -1.2]), np.array([1.5, 1.2, 0.6]), 2 * queries)
    pairs = [(left[i], right[i]) for i in range(queries // 2)]
    pairs += [(near[2 * i], near[2 * i + 1]) for i in range(queries - queries // 2)]

    # raw validity-check throughput (one configuration per call, as OMPL's state checker does)
    Xs = near[: min(len(near), 200)]
    t = time.perf_counter()
    for x in Xs:
        ck.valid(x)
    single_rate = len(Xs) / (time.perf_counter() - t)
    seg_t, seg_n = 0.0, 0
    for a, b in pairs:
        s0 = ck.states_checked
        t = time.perf_counter()
        ck.motion_valid(a, b)
        seg_t += time.perf_counter() - t
        seg_n += ck.states_checked - s0

    print(f"scene: {scene_name}; robot/uvms n = {ck.n}, {len(robot.sphere_radius)} spheres; "
          f"motion step Δ = {model.motion_step_m} m (min {model.motion_min_step_m} m); "
          f"{queries} queries, budget {max_states_checked:,} states checked per query\n")
    print("| planner | solved | median s | max s | median length | median waypoints | states checked/s | "
          "motion checks/query |\n|---|---|---|---|---|---|---|---|")
    solved: list = []  # the RRT-Connect results, shortened below
    for name in ("ompl_rrt_connect", "straight_shortcut"):
        planner = make_planner(name, {"max_states_checked": max_states_checked}, ck)
        res = [planner.plan(a, b, seed=i) for i, (a, b) in enumerate(pairs)]
        ok = [r for r in res if r.ok]
        secs = np.array([r.seconds for r in res])
        rate = sum(r.states_checked for r in res) / secs.sum()
        med = (lambda v: f"{np.median(v):.3f}") if ok else (lambda v: "–")
        mc = np.median([r.stats.get("motion_calls", 1) for r in res])
        print(f"| {name} | {len(ok)}/{len(res)} | {np.median(secs):.3f} | {secs.max():.3f} | "
              f"{med([r.length for r in ok])} | {med([len(r.path) for r in ok])} | {rate:,.0f} | {mc:.0f} |")
        for r in res:
            if not r.ok:
                print(f"|  failure | {r.reason} | | | | | | |")
        if name == "ompl_rrt_connect":
            solved = ok
    from propcover.motion.shorten import ShortenParams, shorten, tool_travel

    sp = ShortenParams()
    before, after, secs = [], [], []
    for i, r in enumerate(solved):
        t = time.perf_counter()
        S, _ = shorten(r.path, ck, sp, seed=i)
        secs.append(time.perf_counter() - t)
        assert ck.path_valid(S) and np.array_equal(S[0], r.path[0]) and np.array_equal(S[-1], r.path[-1])
        before.append(tool_travel(ck.kin, r.path))
        after.append(tool_travel(ck.kin, S))
    if solved:
        print(f"\n| shortening ({sp.attempts} partial shortcuts) of the ompl_rrt_connect paths | paths | "
              "median tool travel before [m] | after [m] | total before → after [m] | median s per path |"
              "\n|---|---|---|---|---|---|")
        print(f"| motion.shorten | {len(solved)} | {np.median(before):.2f} | {np.median(after):.2f} | "
              f"{sum(before):.2f} → {sum(after):.2f} | {np.median(secs):.2f} |")
    print()
    print("| validity check | configurations/s |\n|---|---|")
    print(f"| CollisionChecker.valid, one configuration per call | {single_rate:,.0f} |")
    print(f"| CollisionChecker.motion_valid, batched per segment ({seg_n} states) | {seg_n / seg_t:,.0f} |")


if __name__ == "__main__":
    main()
