"""Batched forward kinematics of a RobotSpec: k_t(ξ), σ_t(ξ), σ_v(ξ), clearance, spheres.

Every method takes ``XI`` of shape (B, n) and returns batched arrays; a single (n,)
configuration returns the same quantities without the batch axis. The FK walks the
pinocchio model's joint placements and axes (see ``chain.py``), vectorised with numpy
over the batch, so thousands of configurations cost a few matrix products per joint.
Positions in metres, world frame; the chart of ξ is documented in ``chain.py``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from propcover.plugins.robot.chain import PRISMATIC, REVOLUTE, Chain, build_chain, rpy_matrix, rpy_rate_axes
from propcover.plugins.robot.artifacts import RobotSpec


@dataclass
class JointPoses:
    """World pose of every pinocchio joint frame for a batch: R (J, B, 3, 3), p (J, B, 3)."""

    R: np.ndarray
    p: np.ndarray



def cross3(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    """a × b of broadcast batches of 3-vectors along ``axis``: the products and differences
    ``np.cross`` computes, in the same order (so the same bits), without its per-call
    axis shuffling, which was a third of the island walks' time (profiled with py-spy)."""
    a0, a1, a2 = (np.take(a, k, axis=axis) for k in range(3))
    b0, b1, b2 = (np.take(b, k, axis=axis) for k in range(3))
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=axis)

class Kinematics:
    """Forward kinematics, Jacobians and limit checks of one robot (numpy, batched)."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.chain: Chain = build_chain(spec.urdf, spec.floating_base)
        self.n: int = self.chain.n
        if len(spec.dof_names) != self.n:
            raise ValueError(f"RobotSpec has {len(spec.dof_names)} dof names, the URDF chart has n = {self.n}")
        self.tool_id = self.chain.frame_id(spec.tool_frame)
        self.vehicle_id = self.chain.frame_id(spec.vehicle_frame)
        self.lower = np.asarray(spec.pos_lower, dtype=float)
        self.upper = np.asarray(spec.pos_upper, dtype=float)
        # spheres grouped by frame so each frame's pose is computed once per call; each
        # group keeps homogeneous centres [c; 1] (4, S_g) for one matrix product per group
        self._sphere_groups: list[tuple[int, np.ndarray, np.ndarray]] = []
        names = list(spec.sphere_frame)
        centers_all = np.asarray(spec.sphere_center, dtype=float).reshape(-1, 3)
        for fname in dict.fromkeys(names):
            idx = np.array([i for i, f in enumerate(names) if f == fname], dtype=np.int64)
            hom = np.vstack([centers_all[idx].T, np.ones((1, len(idx)))])
            self._sphere_groups.append((self.chain.frame_id(fname), idx, hom))
        self.n_spheres = len(names)
        self.sphere_radius = np.asarray(spec.sphere_radius, dtype=float)
        # [P | P K | P K²] per joint (see joint_poses)
        self._rot_blocks = np.zeros((len(self.chain.parent), 3, 3, 3))
        for j in range(1, len(self.chain.parent)):
            a = self.chain.axis[j]
            K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            P = self.chain.place_R[j]
            self._rot_blocks[j] = np.stack([P, P @ K, P @ K @ K])
        # ancestor joints of the tool frame, for the Jacobians
        self._tool_chain = self.chain.ancestors(int(self.chain.frame_joint[self.tool_id]))

    # ---- core -------------------------------------------------------------------------
    @staticmethod
    def _batch(XI: np.ndarray) -> tuple[np.ndarray, bool]:
        XI = np.asarray(XI, dtype=float)
        if XI.ndim == 1:
            return XI[None, :], True
        return XI, False

    def joint_poses(self, XI: np.ndarray) -> JointPoses:
        """World poses of all joint frames for a (B, n) batch (joint 0 = root / base).

        R_j = R_parent·P_j·Rot(a_j, θ) with Rodrigues Rot = I + sin θ K + (1 − cos θ) K², so
        R_j = R_parent·P + sin θ·R_parent·(P K) + (1 − cos θ)·R_parent·(P K²): three (3B × 3)·(3 × 3)
        matrix products per joint instead of B small ones.
        """
        XI, _ = self._batch(XI)
        ch = self.chain
        B, J = XI.shape[0], len(ch.parent)
        R = np.empty((J, B, 3, 3))
        p = np.empty((J, B, 3))
        if ch.floating_base:
            R[0] = rpy_matrix(XI[:, 3:6])
            p[0] = XI[:, 0:3]
        else:
            R[0] = np.eye(3)
            p[0] = 0.0
        XT = np.ascontiguousarray(XI.T)
        for j in range(1, J):
            a = ch.parent[j]
            Ra = R[a].reshape(3 * B, 3)
            pm = p[a] + (Ra @ ch.place_p[j]).reshape(B, 3)
            v = XT[ch.xi_index[j]]
            if ch.kind[j] == REVOLUTE:
                P, PK, PK2 = self._rot_blocks[j]
                Rj = R[j].reshape(3 * B, 3)
                np.matmul(Ra, P, out=Rj)
                Rj += np.repeat(np.sin(v), 3)[:, None] * (Ra @ PK)
                Rj += np.repeat(1.0 - np.cos(v), 3)[:, None] * (Ra @ PK2)
                p[j] = pm
            else:
                Rm = (Ra @ ch.place_R[j]).reshape(B, 3, 3)
                R[j] = Rm
                p[j] = pm + (Rm @ ch.axis[j]) * v[:, None]
        return JointPoses(R, p)

    def _frame(self, jp: JointPoses, fid: int) -> tuple[np.ndarray, np.ndarray]:
        j = self.chain.frame_joint[fid]
        B = jp.R.shape[1]
        Rj = jp.R[j].reshape(3 * B, 3)
        R = (Rj @ self.chain.frame_R[fid]).reshape(B, 3, 3)
        p = jp.p[j] + (Rj @ self.chain.frame_p[fid]).reshape(B, 3)
        return R, p

    def frame_pose(self, XI: np.ndarray, frame: str) -> np.ndarray:
        """Homogeneous world pose of a URDF frame/link: (B, 4, 4)."""
        XI, single = self._batch(XI)
        R, p = self._frame(self.joint_poses(XI), self.chain.frame_id(frame))
        T = np.zeros((XI.shape[0], 4, 4))
        T[:, :3, :3] = R
        T[:, :3, 3] = p
        T[:, 3, 3] = 1.0
        return T[0] if single else T

    # ---- paper quantities -------------------------------------------------------------
    def tool_pose(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_t, n_t) = (k_t(ξ), σ_t(ξ)): tool-frame origin and x-axis (toward the surface)."""
        XI, single = self._batch(XI)
        R, p = self._frame(self.joint_poses(XI), self.tool_id)
        n = R[:, :, 0]
        return (p[0], n[0]) if single else (p, n)

    def vehicle_pose(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(η_p, σ_v(ξ)): vehicle-frame origin and x-axis (surge)."""
        XI, single = self._batch(XI)
        R, p = self._frame(self.joint_poses(XI), self.vehicle_id)
        return (p[0], R[0, :, 0]) if single else (p, R[:, :, 0])

    def sigma_v(self, XI: np.ndarray) -> np.ndarray:
        """σ_v(ξ): the vehicle x-axis unit vector, (B, 3)."""
        return self.vehicle_pose(XI)[1]

    def eta_p(self, XI: np.ndarray) -> np.ndarray:
        """η_p: the vehicle-frame origin in the world, (B, 3)."""
        return self.vehicle_pose(XI)[0]

    def evaluate(self, XI: np.ndarray) -> dict[str, np.ndarray]:
        """All paper quantities from one FK pass: p_t, n_t, eta_p, sigma_v, clearance."""
        XI, single = self._batch(XI)
        jp = self.joint_poses(XI)
        Rt, pt = self._frame(jp, self.tool_id)
        Rv, pv = self._frame(jp, self.vehicle_id)
        sv = Rv[:, :, 0]
        out = {"p_t": pt, "n_t": Rt[:, :, 0], "eta_p": pv, "sigma_v": sv, "clearance": self._clearance(sv, pt, pv)}
        return {k: v[0] for k, v in out.items()} if single else out

    def clearance(self, XI: np.ndarray) -> np.ndarray:
        """σ_v(ξ)·(k_t(ξ) − η_p) of eq. (2e): tool x-coordinate in the vehicle frame [m]."""
        return self.evaluate(XI)["clearance"]

    @staticmethod
    def _clearance(sigma_v: np.ndarray, p_t: np.ndarray, eta_p: np.ndarray) -> np.ndarray:
        """Eq. (2e)'s σ_v·(k_t − η_p) (B,) from the frames' vectors (B, 3)."""
        return np.einsum("bi,bi->b", sigma_v, p_t - eta_p)

    def sphere_centers(self, XI: np.ndarray) -> np.ndarray:
        """World centres of the collision spheres P_R(ξ): (B, S, 3)."""
        XI, single = self._batch(XI)
        out = self._sphere_centers(self.joint_poses(XI))
        return out[0] if single else out

    def sphere_centers_and_clearance(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sphere centres (B, S, 3), clearance (B,)) from one FK pass: what a state check needs
        (``CollisionChecker.evaluate_bounds``), the same values as the two calls."""
        XI, _ = self._batch(XI)
        jp = self.joint_poses(XI)
        _, pt = self._frame(jp, self.tool_id)
        Rv, pv = self._frame(jp, self.vehicle_id)
        return self._sphere_centers(jp), self._clearance(Rv[:, :, 0], pt, pv)

    def _sphere_centers(self, jp: JointPoses) -> np.ndarray:
        """Sphere centres (B, S, 3) from joint poses."""
        B = jp.R.shape[1]
        out = np.empty((B, self.n_spheres, 3))
        H = np.empty((B, 3, 4))
        for fid, idx, hom in self._sphere_groups:
            R, p = self._frame(jp, fid)
            H[:, :, :3] = R
            H[:, :, 3] = p
            world = (H.reshape(3 * B, 4) @ hom).reshape(B, 3, len(idx))
            if idx[-1] - idx[0] + 1 == len(idx):  # contiguous block of spheres: slice assignment
                out[:, idx[0]:idx[-1] + 1, :] = world.transpose(0, 2, 1)
            else:
                out[:, idx, :] = world.transpose(0, 2, 1)
        return out

    def within_limits(self, XI: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """ξ_min − tol ≤ ξ ≤ ξ_max + tol for every DOF: bool (B,)."""
        XI, single = self._batch(XI)
        ok = np.all((XI >= self.lower - tol) & (XI <= self.upper + tol), axis=1)
        return ok[0] if single else ok

    # ---- Jacobians --------------------------------------------------------------------
    def frame_jacobian(self, XI: np.ndarray, frame: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World-aligned Jacobian of a frame w.r.t. ξ: (J_lin (B,3,n), J_ang (B,3,n), R (B,3,3)).

        J_lin = ∂p_frame/∂ξ; J_ang maps ξ̇ to the frame's world angular velocity, so the
        derivative of any frame-fixed axis u is J_ang × u (column-wise).
        """
        XI, single = self._batch(XI)
        fid = self.chain.frame_id(frame)
        jp = self.joint_poses(XI)
        Jl, Ja, R = self._jacobian(XI, jp, fid)
        return (Jl[0], Ja[0], R[0]) if single else (Jl, Ja, R)

    def _jacobian(self, XI, jp: JointPoses, fid: int):
        ch = self.chain
        B = XI.shape[0]
        R, p = self._frame(jp, fid)
        Jl = np.zeros((B, 3, self.n))
        Ja = np.zeros((B, 3, self.n))
        if ch.floating_base:
            Jl[:, 0, 0] = Jl[:, 1, 1] = Jl[:, 2, 2] = 1.0
            W = rpy_rate_axes(XI[:, 3:6])  # (B, 3, 3): row k = axis of rate k
            r = p - jp.p[0]
            for k in range(3):
                Ja[:, :, 3 + k] = W[:, k]
                Jl[:, :, 3 + k] = cross3(W[:, k], r)
        for j in ch.ancestors(int(ch.frame_joint[fid])):
            a = jp.R[j] @ ch.axis[j]  # world axis (invariant under the joint's own motion)
            c = ch.xi_index[j]
            if ch.kind[j] == PRISMATIC:
                Jl[:, :, c] += a
            else:
                Ja[:, :, c] += a
                Jl[:, :, c] += cross3(a, p - jp.p[j])
        return Jl, Ja, R

    def tool_jacobians(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(J_p, J_n): ∂k_t/∂ξ and ∂σ_t/∂ξ, each (B, 3, n)."""
        XI, single = self._batch(XI)
        Jl, Ja, R = self._jacobian(XI, self.joint_poses(XI), self.tool_id)
        n = R[:, :, 0]
        Jn = cross3(Ja, n[:, :, None], axis=1)
        return (Jl[0], Jn[0]) if single else (Jl, Jn)

    def clearance_jacobian(self, XI: np.ndarray) -> np.ndarray:
        """∂/∂ξ of σ_v·(k_t − η_p): (B, n)."""
        XI, single = self._batch(XI)
        jp = self.joint_poses(XI)
        Jt, _, _ = self._jacobian(XI, jp, self.tool_id)
        Jv, Jva, Rv = self._jacobian(XI, jp, self.vehicle_id)
        pt = self._frame(jp, self.tool_id)[1]
        pv = self._frame(jp, self.vehicle_id)[1]
        sv = Rv[:, :, 0]
        dsv = np.cross(Jva, sv[:, :, None], axisa=1, axisb=1, axisc=1)  # (B,3,n)
        d = pt - pv
        g = np.einsum("bi,bin->bn", sv, Jt - Jv) + np.einsum("bin,bi->bn", dsv, d)
        return g[0] if single else g
