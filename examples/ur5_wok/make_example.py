#!/usr/bin/env python3
"""Write the fixed-base example's scene: a wok (the inside of a spherical cap) and its targets.

``wok.stl``: the cap's inner face, 0.25 m across the rim and 0.045 m deep, in front of the
arm's base (triangles face up, into the wok: the side the tool cleans). ``targets.csv``:
target poses on concentric rings of that face, ~2.5 cm apart, in the pose format of a
published coverage planner (``time,target-POS_X..Z,target-ROT_X..W``, the tool's z axis
pointing into the surface). ``scan.xyz``: a simulated scan of the wok (3 mm spacing, σ = 2 mm,
50 stray points) for ``+experiment=ur5_wok_scan``. Deterministic: the files in this folder
are its output.

    .venv/bin/python examples/ur5_wok/make_example.py [--out examples/ur5_wok]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

CENTRE = np.array([0.45, 0.10, -0.10])  # the rim's centre [m] (base frame)
RIM_RADIUS_M = 0.125
SPHERE_RADIUS_M = (RIM_RADIUS_M ** 2 + 0.045 ** 2) / (2 * 0.045)  # a cap 0.045 m deep
RINGS = 24  # mesh resolution: rings and segments of the cap's triangulation
SEGMENTS = 96
TARGET_SPACING_M = 0.025


def cap_point(rho: np.ndarray, ang: np.ndarray) -> np.ndarray:
    """Points of the inner cap at rim-plane radius ``rho`` and angle ``ang`` (the bottom at rho = 0)."""
    z = SPHERE_RADIUS_M - np.sqrt(SPHERE_RADIUS_M ** 2 - rho ** 2)  # height above the bottom
    depth = SPHERE_RADIUS_M - math.sqrt(SPHERE_RADIUS_M ** 2 - RIM_RADIUS_M ** 2)
    return np.stack([CENTRE[0] + rho * np.cos(ang), CENTRE[1] + rho * np.sin(ang), CENTRE[2] - depth + z], axis=-1)


def inner_normal(p: np.ndarray) -> np.ndarray:
    """Unit normals of the inner face (toward the sphere's centre, up into the wok)."""
    depth = SPHERE_RADIUS_M - math.sqrt(SPHERE_RADIUS_M ** 2 - RIM_RADIUS_M ** 2)
    c = np.array([CENTRE[0], CENTRE[1], CENTRE[2] - depth + SPHERE_RADIUS_M])
    n = c - p
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def wok_mesh() -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of the inner cap: a centre vertex and RINGS rings of SEGMENTS vertices."""
    verts = [cap_point(np.zeros(1), np.zeros(1))]
    for i in range(1, RINGS + 1):
        rho = RIM_RADIUS_M * i / RINGS
        ang = 2 * math.pi * np.arange(SEGMENTS) / SEGMENTS
        verts.append(cap_point(np.full(SEGMENTS, rho), ang))
    V = np.concatenate(verts)
    F = []
    for s in range(SEGMENTS):
        F.append([0, 1 + s, 1 + (s + 1) % SEGMENTS])
    for i in range(1, RINGS):
        a, b = 1 + (i - 1) * SEGMENTS, 1 + i * SEGMENTS
        for s in range(SEGMENTS):
            s1 = (s + 1) % SEGMENTS
            F += [[a + s, b + s, b + s1], [a + s, b + s1, a + s1]]
    F = np.array(F, dtype=np.int64)
    # orient every triangle up (into the wok: the cleaned side)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    flip = np.einsum("ij,ij->i", n, inner_normal(V[F].mean(axis=1))) < 0
    F[flip] = F[flip][:, ::-1]
    return V, F


def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of rotation matrices (K, 3, 3) (Shepperd's method, w ≥ 0 branch first)."""
    out = np.empty((len(R), 4))
    for k, M in enumerate(R):
        w = math.sqrt(max(0.0, 1 + M[0, 0] + M[1, 1] + M[2, 2])) / 2
        if w > 1e-6:
            out[k] = [(M[2, 1] - M[1, 2]) / (4 * w), (M[0, 2] - M[2, 0]) / (4 * w), (M[1, 0] - M[0, 1]) / (4 * w), w]
        else:
            i = int(np.argmax(np.diag(M)))
            j, m = (i + 1) % 3, (i + 2) % 3
            s = math.sqrt(max(0.0, 1 + M[i, i] - M[j, j] - M[m, m])) * 2
            q = np.zeros(4)
            q[i], q[j], q[m], q[3] = s / 4, (M[j, i] + M[i, j]) / s, (M[m, i] + M[i, m]) / s, (M[m, j] - M[j, m]) / s
            out[k] = q
    return out


def targets() -> tuple[np.ndarray, np.ndarray]:
    """Target positions (K, 3) on rings of the inner face (~TARGET_SPACING_M apart, inset 1.5 cm
    from the rim) and tool orientations (K, 3, 3) with z into the surface."""
    P = [cap_point(np.zeros(1), np.zeros(1))]
    rings = int((RIM_RADIUS_M - 0.015) / TARGET_SPACING_M)
    for i in range(1, rings + 1):
        rho = (RIM_RADIUS_M - 0.015) * i / rings
        m = max(6, round(2 * math.pi * rho / TARGET_SPACING_M))
        ang = 2 * math.pi * (np.arange(m) + 0.5 * (i % 2)) / m
        P.append(cap_point(np.full(m, rho), ang))
    P = np.concatenate(P)
    z = -inner_normal(P)  # tool z into the surface
    x = np.cross(np.array([0.0, 0.0, 1.0]), z)
    x[np.linalg.norm(x, axis=1) < 1e-9] = [1.0, 0.0, 0.0]
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    return P, np.stack([x, y, z], axis=-1)


def scan(V: np.ndarray, F: np.ndarray, spacing_m: float = 0.003, sigma_m: float = 0.002, strays: int = 50) -> np.ndarray:
    """A simulated laser scan of the wok: area-uniform points ~``spacing_m`` apart with
    Gaussian noise σ = ``sigma_m`` and ``strays`` outliers in the box around it (seeded)."""
    import trimesh

    m = trimesh.Trimesh(V, F, process=False)
    P = np.asarray(trimesh.sample.sample_surface_even(m, int(m.area / spacing_m ** 2), seed=1)[0])
    rng = np.random.default_rng(0)
    P = P + rng.normal(scale=sigma_m, size=P.shape)
    lo, hi = V.min(axis=0) - 0.05, V.max(axis=0) + 0.05
    return np.vstack([P, rng.uniform(lo, hi, size=(strays, 3))])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    a = ap.parse_args()
    import trimesh

    V, F = wok_mesh()
    trimesh.Trimesh(V, F, process=False).export(a.out / "wok.stl")
    np.savetxt(a.out / "scan.xyz", scan(V, F), fmt="%.5f")
    P, R = targets()
    q = quaternion_from_matrix(R)
    with open(a.out / "targets.csv", "w") as f:
        f.write("time,target-POS_X,target-POS_Y,target-POS_Z,target-ROT_X,target-ROT_Y,target-ROT_Z,target-ROT_W\n")
        for k in range(len(P)):
            f.write(f"{k:d}," + ",".join(f"{v:.6f}" for v in (*P[k], *q[k])) + "\n")
    print(f"wrote {a.out / 'wok.stl'} ({len(F)} triangles), {a.out / 'scan.xyz'} and {a.out / 'targets.csv'} "
          f"({len(P)} targets)")


if __name__ == "__main__":
    main()
