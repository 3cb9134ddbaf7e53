"""area_coverage: the tool disk's swept area on known flat surfaces."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.verify.metrics import area_coverage, sample_surfaces


def square(side: float = 1.0, n: int = 8, normal_z: float = 1.0, z: float = 0.0) -> SurfaceSet:
    """A flat square [0, side]² at height z, triangulated n × n, face normals ±z."""
    g = np.linspace(0.0, side, n + 1)
    X, Y = np.meshgrid(g, g, indexing="ij")
    V = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)])
    F = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            F += [[a, b, c], [a, c, d]] if normal_z > 0 else [[a, c, b], [a, d, c]]
    return SurfaceSet(names=["sq"], vertices=[V], faces=[np.asarray(F, np.int64)], root_vertices=[np.array([0])])


def stroke(p0, p1, step=0.004):
    L = float(np.linalg.norm(np.subtract(p1, p0)))
    s = np.linspace(0.0, 1.0, int(np.ceil(L / step)) + 1)
    return np.asarray(p0, float) + s[:, None] * (np.asarray(p1, float) - np.asarray(p0, float))


def test_samples_are_area_uniform_and_deterministic():
    big, small = square(1.0), square(0.5, z=2.0)
    two = SurfaceSet(names=["a", "b"], vertices=big.vertices + small.vertices, faces=big.faces + small.faces,
                     root_vertices=[np.array([0])] * 2)
    p, n = sample_surfaces(two, 20_000, seed=3)
    assert np.mean(p[:, 2] > 1.0) == pytest.approx(0.25 / 1.25, abs=0.01)  # ∝ area
    assert np.allclose(n, [0, 0, 1])
    assert np.histogram(p[p[:, 2] < 1, 0], bins=4, range=(0, 1))[0].std() < 0.05 * np.sum(p[:, 2] < 1) / 4
    assert np.array_equal(sample_surfaces(two, 100, seed=3)[0], sample_surfaces(two, 100, seed=3)[0])


def test_one_straight_stroke_covers_2rL_plus_pi_r2():
    r, L = 0.05, 0.6
    c = stroke([0.2, 0.5, 0.002], [0.2 + L, 0.5, 0.002])  # 2 mm above the surface
    axes = np.tile([0.0, 0.0, -1.0], (len(c), 1))  # σ_t toward the surface (normal +z)
    got = area_coverage(square(), c, axes, r, depth_m=0.01, n_samples=40_000)
    assert got == pytest.approx(2 * r * L + np.pi * r ** 2, rel=0.03)


def test_far_face_depth_and_sides_are_not_counted():
    r = 0.05
    c = stroke([0.3, 0.5, 0.002], [0.7, 0.5, 0.002])
    down = np.tile([0.0, 0.0, -1.0], (len(c), 1))
    # a face whose normal points along σ_t (the far face of a thin blade) is not pressed
    assert area_coverage(square(normal_z=-1.0), c, down, r, 0.01, 5_000) == 0.0
    # a disk 3 cm above the surface does not touch it
    assert area_coverage(square(), c + [0, 0, 0.03], down, r, 0.01, 5_000) == 0.0
    # a disk standing on edge (axis ⟂ the normal) does not press the face
    assert area_coverage(square(), c, np.tile([0.0, 1.0, 0.0], (len(c), 1)), r, 0.01, 5_000) == 0.0
    assert area_coverage(square(), np.zeros((0, 3)), np.zeros((0, 3)), r, 0.01, 5_000) == 0.0
