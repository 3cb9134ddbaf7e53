"""A simulated laser scan of meshes, for tests, benchmarks and examples of ``scene=point_cloud``.

What a scanner outside the objects records: points on every object's visible skin (not
where two objects overlap, e.g. a blade's root inside the hub), area-uniform at a spacing per
object, with Gaussian noise, unscanned patches (holes), stray points, and normals pointing out
of the objects toward the scanner (perturbed). Everything is seeded: the same call gives the
same cloud.

    python -m propcover.plugins.scene.simulated_scan --out scan.xyzn   # the default scene
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class ScanSpec:
    """How the simulated scanner samples: noise, holes, strays, normal perturbation (SI units)."""

    sigma_m: float = 0.002  # Gaussian noise of every coordinate [m]
    holes: int = 6  # unscanned discs, centred on random points of the surfaces to clean
    hole_radius_m: float = 0.015
    strays: int = 100  # uniform outliers in the objects' bounding box (padded 5 cm)
    normal_noise_rad: float = 0.05  # std of the normals' perturbation
    seed: int = 0


def _inside(V: np.ndarray, F: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Mask of points inside a closed mesh (Open3D ray-casting occupancy)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(V, np.float32)), o3d.core.Tensor(np.asarray(F, np.uint32)))
    return scene.compute_occupancy(o3d.core.Tensor(np.asarray(P, np.float32))).numpy() > 0


def simulate_scan(meshes: list[tuple[np.ndarray, np.ndarray]], spacing_m: list[float], holes_on: list[bool],
                  spec: ScanSpec = ScanSpec()) -> tuple[np.ndarray, np.ndarray]:
    """(points, unit normals) of a scan of closed ``meshes``: each sampled ``spacing_m[k]``
    apart, points inside another mesh dropped, ``spec.holes`` discs cut from the meshes
    with ``holes_on``, noise and strays added (the strays' normals are random)."""
    import trimesh

    rng = np.random.default_rng(spec.seed)
    pts, nrm, hole_ok = [], [], []
    for k, ((V, F), h) in enumerate(zip(meshes, spacing_m)):
        m = trimesh.Trimesh(V, F, process=False)
        P, face = trimesh.sample.sample_surface_even(m, max(int(m.area / h ** 2), 10), seed=spec.seed + k)
        keep = np.ones(len(P), bool)
        for j, (V2, F2) in enumerate(meshes):
            if j != k:
                keep &= ~_inside(V2, F2, P)
        pts.append(np.asarray(P)[keep])
        nrm.append(np.asarray(m.face_normals)[face[keep]])
        hole_ok.append(np.full(keep.sum(), holes_on[k]))
    P, N, ok = np.vstack(pts), np.vstack(nrm), np.concatenate(hole_ok)
    if spec.holes and ok.any():
        centres = P[rng.choice(np.flatnonzero(ok), size=spec.holes, replace=False)]
        d = np.linalg.norm(P[:, None, :] - centres[None], axis=2).min(axis=1)
        P, N = P[d > spec.hole_radius_m], N[d > spec.hole_radius_m]
    P = P + rng.normal(scale=spec.sigma_m, size=P.shape)
    N = N + rng.normal(scale=spec.normal_noise_rad, size=N.shape)
    lo, hi = P.min(axis=0) - 0.05, P.max(axis=0) + 0.05
    S = rng.uniform(lo, hi, size=(spec.strays, 3))
    NS = rng.normal(size=(spec.strays, 3))
    P, N = np.vstack([P, S]), np.vstack([N, NS])
    return P, N / np.linalg.norm(N, axis=1, keepdims=True)


def default_scene_scan(spec: ScanSpec = ScanSpec(), blade_spacing_m: float = 0.003, hub_spacing_m: float = 0.004,
                       rudder_spacing_m: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """The default scene (``scene=bseries_rudder`` as configured) scanned: blades 3 mm, hub
    4 mm, rudder 5 mm apart, holes on the blades."""
    from propcover.plugins.scene.generated import BSeriesRudderParams, generate

    _, obstacles, _, _ = generate(BSeriesRudderParams())
    spacing = {"hub": hub_spacing_m, "rudder": rudder_spacing_m}
    return simulate_scan(list(zip(obstacles.vertices, obstacles.faces)),
                         [spacing.get(n, blade_spacing_m) for n in obstacles.names],
                         [n.startswith("prop_blade") for n in obstacles.names], spec)


def write_xyzn(path: Path, P: np.ndarray, N: np.ndarray) -> None:
    """An XYZN text cloud (x y z nx ny nz per line, metres), 0.1 mm / 1e-4 resolution."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.hstack([P, N]), fmt="%.4f")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write a simulated noisy scan of the default propeller scene "
                                             "(XYZN text) for scene=point_cloud (+experiment=propeller_scan).")
    ap.add_argument("--out", type=Path, default=Path("scan.xyzn"), help="output file (default: scan.xyzn)")
    ap.add_argument("--sigma-m", type=float, default=ScanSpec.sigma_m, help="noise σ [m] (default 0.002)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    P, N = default_scene_scan(ScanSpec(sigma_m=a.sigma_m, seed=a.seed))
    write_xyzn(a.out, P, N)
    print(f"wrote {a.out}: {len(P)} points with normals (σ = {1000 * a.sigma_m:.1f} mm)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
