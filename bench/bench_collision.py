"""Collision throughput: d_O(ξ) for batches of 10,000 UVMS configurations, and fcl timings.

Prints a Markdown table. Per-core figures: BLAS threads are set to 1 below before numpy
loads, and timings are CPU (process) time, best of several runs. The Open3D grid build
uses all cores and is given as wall time. Scene: the default ``scene/bseries_rudder`` (falls back
to a box-and-cylinder scene, said in the table, if that plugin cannot be built).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy.ndimage import map_coordinates  # noqa: E402

from propcover.core.registry import REGISTRY  # noqa: E402
from propcover.core.testing import run_stage  # noqa: E402
from propcover.plugins.collision.checker import CollisionChecker  # noqa: E402
from propcover.plugins.collision.geometry import FclDistance, GridSDF  # noqa: E402
from propcover.plugins.collision.model import make_model  # noqa: E402
from propcover.plugins.collision.sdf_grid import SdfGridParams  # noqa: E402


def best(fn, repeat: int = 5) -> float:
    """Best CPU time [s] of ``repeat`` calls (process time: on a shared machine this is what one
    core spends, not the wall time of waiting for it; the numpy parts run single-threaded)."""
    t_best = np.inf
    for _ in range(repeat):
        t = time.process_time()
        fn()
        t_best = min(t_best, time.process_time() - t)
    return t_best


def fallback_scene():
    import trimesh

    from propcover.plugins.scene.artifacts import ObstacleSet

    rudder = trimesh.creation.box(extents=[0.15, 0.8, 1.3])
    rudder.apply_translation([0.8, 0, 0.1])
    hub = trimesh.creation.cylinder(radius=0.07, height=0.8, sections=64)
    hub.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    return ObstacleSet(names=["rudder", "hub"], vertices=[rudder.vertices, hub.vertices],
                       faces=[rudder.faces, hub.faces],
                       no_go=[{"name": "behind", "type": "halfspace", "normal": [-1, 0, 0], "offset": 0.4}])


def main(B: int = 10_000) -> None:
    rows: list[tuple[str, str]] = []
    try:
        obstacles = run_stage(REGISTRY.get("scene", "bseries_rudder"), {}, {})["obstacles"]
        scene_name = "scene/bseries_rudder (default)"
    except Exception as exc:  # noqa: BLE001 - benchmark falls back and says so
        obstacles, scene_name = fallback_scene(), f"box fallback ({type(exc).__name__}: {exc})"
    robot = run_stage(REGISTRY.get("robot", "uvms"), {}, {})["robot"]
    p = SdfGridParams()
    t = time.perf_counter()
    model = make_model(obstacles, "sdf_grid", p)
    t_build = time.perf_counter() - t
    ck = CollisionChecker(model, robot)
    kin = ck.kin
    S = len(robot.sphere_radius)

    # configurations around the propeller and rudder (in front of the hull's no-go halfspace),
    # random attitude and arm
    rng = np.random.default_rng(0)
    X = rng.uniform(robot.pos_lower, robot.pos_upper, size=(B, kin.n))
    X[:, :3] = rng.uniform([-0.3, -1.2, -1.2], [1.5, 1.2, 0.8], size=(B, 3))
    C = kin.sphere_centers(X)
    P = C.reshape(-1, 3)
    grid = GridSDF(model.grid_origin, model.spacing_m, model.grid)
    G = model.grid
    U = ((P - model.grid_origin) / model.spacing_m).T.astype(np.float32)

    t_fk = best(lambda: kin.sphere_centers(X))
    t_lookup = best(lambda: grid(P))
    t_mc = best(lambda: map_coordinates(G, U, order=1, mode="nearest", prefilter=False))
    t_dO = best(lambda: ck.d_O(X))
    t_valid = best(lambda: ck.valid(X))
    t_sph = best(lambda: ck.sphere_clearance(C).min(axis=1))

    fcl_d = FclDistance(model.vertices, model.faces)
    Pq = P[:2000]
    t_fcl_pt = best(lambda: fcl_d.point_distance(Pq), repeat=2) / len(Pq)
    Xv = X[:100]
    t_fcl_cfg = best(lambda: ck.min_distance(Xv), repeat=2) / len(Xv)

    top = model.grid_origin + model.spacing_m * (np.array(G.shape) - 1)
    in_grid = np.all((C > model.grid_origin) & (C < top), axis=(1, 2))
    Xin = X[in_grid][:500]  # outside the grid d_O is only a lower bound
    err = np.abs(ck.d_O(Xin) - ck.min_distance(Xin))
    frac_valid = float(ck.valid(X).mean())
    rows += [
        ("scene", scene_name),
        ("robot", f"robot/uvms, n = {kin.n}, S = {S} spheres"),
        ("SDF grid", f"{tuple(G.shape)} nodes at {model.spacing_m} m = {G.nbytes / 1e6:.1f} MB float32; "
                     f"build {t_build:.1f} s (Open3D, all cores)"),
        ("grid error on validation points (max)", f"{model.grid_error_m * 1000:.2f} mm"),
        (f"|d_O(grid) − d_O(fcl exact)| on {len(Xin)} configs inside the grid",
         f"max {err.max() * 1000:.2f} mm, median {np.median(err) * 1000:.2f} mm "
         f"({1 - in_grid.mean():.0%} of the batch has a sphere outside the grid)"),
        (f"trilinear lookup, numpy two-gather 'quad' layout ({B * S:,} points)", f"{t_lookup * 1e3:.1f} ms = {B * S / t_lookup / 1e6:.2f} M points/s"),
        ("trilinear lookup, scipy.ndimage.map_coordinates", f"{t_mc * 1e3:.1f} ms = {B * S / t_mc / 1e6:.2f} M points/s"),
        ("d_O from given sphere centres (lookup − radii, min)", f"{t_sph * 1e3:.1f} ms = {B / t_sph:,.0f} configurations/s"),
        ("Kinematics.sphere_centers (robot family FK)", f"{t_fk * 1e3:.1f} ms = {B / t_fk:,.0f} configurations/s"),
        (f"**d_O(ξ) end to end, batch {B:,}**", f"**{t_dO * 1e3:.1f} ms = {B / t_dO:,.0f} configurations/s** (target ≥ 200,000)"),
        ("valid(ξ) (limits + clearance + d_O)", f"{t_valid * 1e3:.1f} ms = {B / t_valid:,.0f} configurations/s "
                                                f"({frac_valid:.0%} of the batch valid)"),
        ("fcl exact point-to-meshes distance", f"{t_fcl_pt * 1e6:.1f} µs per point"),
        ("fcl exact min_distance(ξ) (all spheres, with sign)", f"{t_fcl_cfg * 1e3:.2f} ms per configuration"),
    ]
    print("| quantity | value |\n|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()
