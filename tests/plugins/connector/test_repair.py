"""ik.repair: null-space collision repair keeps the tool on (p, n) and clears the obstacle."""
from __future__ import annotations

import numpy as np

from propcover.plugins.ik.repair import repair
from propcover.plugins.robot.kinematics import Kinematics


def test_repair_moves_the_vehicle_out_of_a_ball_and_keeps_the_tool_pose(scene):
    kin = Kinematics(scene.robot)
    ik, s = scene.ik, scene.samples
    rows = np.flatnonzero(ik.family == 0)[:6]
    X0, P, N = ik.configs[rows], s.points[ik.point[rows]], s.normals[ik.point[rows]]
    # a ball obstacle beside each vehicle, 5 cm into its nearest collision sphere
    C = kin.sphere_centers(X0)
    eta, sig = kin.vehicle_pose(X0)
    side = np.cross(sig, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    R_o = 0.15
    reach = np.einsum("bsi,bi->bs", C - eta[:, None], side) + kin.sphere_radius  # sphere extents along `side`
    o = eta + side * (reach.max(axis=1) + R_o - 0.05)[:, None]

    def sdf(q: np.ndarray) -> np.ndarray:
        """Distance to the ball of the configuration each point belongs to (batches of B·S points)."""
        q = q.reshape(-1, 3)
        k = np.resize(np.repeat(np.arange(len(rows)), kin.n_spheres), len(q))
        return np.linalg.norm(q - o[k], axis=1) - R_o

    def clearance(X):
        return (sdf(kin.sphere_centers(X).reshape(-1, 3)).reshape(len(X), -1) - kin.sphere_radius).min(axis=1)

    assert (clearance(X0) < -0.02).all()
    X = repair(kin, sdf, X0, P, N, margin_m=0.01)
    assert (clearance(X) > 0.0).all()
    ev = kin.evaluate(X)
    assert np.linalg.norm(ev["p_t"] - P, axis=1).max() < 1e-4
    assert np.abs(np.einsum("bi,bi->b", ev["n_t"], N) + 1.0).max() < 1e-3
    assert kin.within_limits(X).all()
    # rows that are already clear stay exactly as they are
    far = lambda q: np.full(len(q.reshape(-1, 3)), 1.0)  # noqa: E731
    assert np.array_equal(repair(kin, far, X0, P, N), X0)
