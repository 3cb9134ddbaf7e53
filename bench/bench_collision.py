"""Collision throughput: d_O(ξ) for batches of 10,000 UVMS configurations, and fcl timings.

d_O is banded exact (grid above the band, Open3D exact inside it, see checker.py); the
plain-grid d_O of before is timed too ("grid only"), for random configurations around the
propeller and for contact-like ones (the tool exactly at random blade points, arm random,
vehicle placed by ``plugins.ik.problem.vehicle_seed``).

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

from propcover.plugins.scene.artifacts import SurfaceSet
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
    robot = run_stage(REGISTRY.get("robot", "uvms"), {}, {"surfaces": SurfaceSet.empty()})["robot"]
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
    t_dO_grid = best(lambda: ck.sphere_clearance(kin.sphere_centers(X), grid_only=True).min(axis=1))
    ck.exact_queries = 0
    ck.d_O(X)
    exact_per_cfg = ck.exact_queries / B

    # contact-like configurations: tool on random blade points, σ_t = −n (outward normal)
    import trimesh

    from propcover.plugins.ik.problem import vehicle_seed
    from propcover.plugins.ik.propagate import q_samples

    surf = run_stage(REGISTRY.get("scene", "bseries_rudder"), {}, {})["surfaces"] if "default" in scene_name else None
    if surf is not None:
        allm = trimesh.util.concatenate([trimesh.Trimesh(v, f) for v, f in zip(surf.vertices, surf.faces)])
        pts, fi = trimesh.sample.sample_surface(allm, B, seed=1)
        nrm = np.array(allm.face_normals[fi])
        nrm[ck.exact_sdf(pts + 0.01 * nrm) <= 0] *= -1  # outward
        Xc = vehicle_seed(kin, q_samples(robot, B, 3), pts, nrm)
        t_c = best(lambda: ck.d_O(Xc))
        t_c_grid = best(lambda: ck.sphere_clearance(kin.sphere_centers(Xc), grid_only=True).min(axis=1))
        ck.exact_queries = 0
        ok_c = ck.valid(Xc)
        exact_c = ck.exact_queries / B
        Xcv = Xc[ok_c][:300]
        agree_c = float(np.max(np.abs(ck.d_O(Xcv) - ck.min_distance(Xcv)))) if len(Xcv) else float("nan")
        g_c = ck.sphere_clearance(kin.sphere_centers(Xc[ok_c][:2000]), grid_only=True).min(axis=1)
        hidden = int(np.sum((g_c > 0) & (ck.min_distance(Xc[ok_c][:2000]) < 0)))
        g_all = ck.sphere_clearance(kin.sphere_centers(Xc[:2000]), grid_only=True).min(axis=1)
        ex_all = ck.min_distance(Xc[:2000])
        grid_fooled = int(np.sum((g_all > 0) & (ex_all < 0)))
    t_valid = best(lambda: ck.valid(X))
    t_sph = best(lambda: ck.sphere_clearance(C, grid_only=True).min(axis=1))

    fcl_d = FclDistance(model.vertices, model.faces)
    Pq = P[:2000]
    t_fcl_pt = best(lambda: fcl_d.point_distance(Pq), repeat=2) / len(Pq)
    t_o3d_pt = best(lambda: ck._near_sdf(Pq), repeat=3) / len(Pq)
    Xv = X[:100]
    t_fcl_cfg = best(lambda: ck.min_distance(Xv), repeat=2) / len(Xv)

    top = model.grid_origin + model.spacing_m * (np.array(G.shape) - 1)
    in_grid = np.all((C > model.grid_origin) & (C < top), axis=(1, 2))
    Xin = X[in_grid][:500]  # outside the grid d_O is only a lower bound
    err_grid = np.abs(ck.sphere_clearance(kin.sphere_centers(Xin), grid_only=True).min(axis=1) - ck.min_distance(Xin))
    d_in, ex_in = ck.d_O(Xin), ck.min_distance(Xin)
    err = np.abs(d_in - ex_in)
    in_band = (d_in <= ck.exact_band_m) & (d_in > -ck.exact_band_m)  # not certainly colliding (those keep the grid)
    frac_valid = float(ck.valid(X).mean())
    rows += [
        ("scene", scene_name),
        ("robot", f"robot/uvms, n = {kin.n}, S = {S} spheres"),
        ("SDF grid", f"{tuple(G.shape)} nodes at {model.spacing_m} m = {G.nbytes / 1e6:.1f} MB float32; "
                     f"build {t_build:.1f} s (Open3D, all cores)"),
        ("grid error on validation points (max)", f"{model.grid_error_m * 1000:.2f} mm"),
        ("exact band (grid clearance ≤ this is answered exactly)", f"{ck.exact_band_m * 1000:.2f} mm "
         f"(worst-case grid error {ck.grid_error_bound_m * 1000:.2f} mm + slack)"),
        (f"|grid-only d_O − d_O(fcl exact)| on {len(Xin)} configs inside the grid",
         f"max {err_grid.max() * 1000:.2f} mm, median {np.median(err_grid) * 1000:.2f} mm "
         f"({1 - in_grid.mean():.0%} of the batch has a sphere outside the grid)"),
        (f"|banded d_O − d_O(fcl exact)|, same configs: {int(in_band.sum())} with |d_O| ≤ band / rest (far, or certainly colliding: grid values)",
         f"max {err[in_band].max() if in_band.any() else 0:.2e} m / {err[~in_band].max() * 1000:.2f} mm"),
        (f"trilinear lookup, numpy two-gather 'quad' layout ({B * S:,} points)", f"{t_lookup * 1e3:.1f} ms = {B * S / t_lookup / 1e6:.2f} M points/s"),
        ("trilinear lookup, scipy.ndimage.map_coordinates", f"{t_mc * 1e3:.1f} ms = {B * S / t_mc / 1e6:.2f} M points/s"),
        ("grid-only d_O from given sphere centres (lookup − radii, min)", f"{t_sph * 1e3:.1f} ms = {B / t_sph:,.0f} configurations/s"),
        ("Kinematics.sphere_centers (robot family FK)", f"{t_fk * 1e3:.1f} ms = {B / t_fk:,.0f} configurations/s"),
        (f"d_O(ξ) grid only (before the band), batch {B:,}", f"{t_dO_grid * 1e3:.1f} ms = {B / t_dO_grid:,.0f} configurations/s"),
        (f"**d_O(ξ) banded exact, end to end, batch {B:,}**", f"**{t_dO * 1e3:.1f} ms = {B / t_dO:,.0f} configurations/s** "
                                                             f"(target ≥ 200,000); {exact_per_cfg:.3f} exact sphere queries per configuration"),
        ("valid(ξ) (limits + clearance + d_O)", f"{t_valid * 1e3:.1f} ms = {B / t_valid:,.0f} configurations/s "
                                                f"({frac_valid:.0%} of the batch valid)"),
        ("fcl exact point-to-meshes distance", f"{t_fcl_pt * 1e6:.1f} µs per point"),
        ("Open3D exact point distance + occupancy + no-go (the band's query)", f"{t_o3d_pt * 1e6:.1f} µs per point"),
        ("fcl exact min_distance(ξ) (all spheres, with sign)", f"{t_fcl_cfg * 1e3:.2f} ms per configuration"),
    ]
    if surf is not None:
        rows += [
            (f"contact-like configurations (tool at the blade), batch {B:,}: grid only / banded",
             f"{B / t_c_grid:,.0f} / **{B / t_c:,.0f} configurations/s**; {exact_c:.2f} exact sphere queries per "
             f"configuration; {ok_c.mean():.0%} valid"),
            ("contact-like: grid d_O > 0 but exact < 0 (of the first 2,000) / among banded-valid",
             f"{grid_fooled} / {hidden}; max |banded d_O − fcl| on {len(Xcv)} valid ones {agree_c:.1e} m"),
        ]
    print("| quantity | value |\n|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()
