"""FK throughput of the robot family: batched numpy Kinematics vs a pinocchio Python loop.

Prints a Markdown table of configurations per second (UVMS, n = 10) for the tool pose
(k_t, σ_t), the tool Jacobians, and the collision-sphere centres.
"""
from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from propcover.plugins.robot.chain import to_pinocchio_q
from propcover.plugins.robot.kinematics import Kinematics
from propcover.plugins.robot.uvms import UVMSParams, build_uvms_spec


def rate(fn, count: int, repeat: int = 3) -> float:
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return count / best


def main(B: int = 10_000) -> None:
    spec = build_uvms_spec(UVMSParams())
    kin = Kinematics(spec)
    rng = np.random.default_rng(0)
    XI = rng.uniform(spec.pos_lower, spec.pos_upper, (B, kin.n))
    model = pin.buildModelFromXML(spec.urdf, pin.JointModelFreeFlyer())
    data = model.createData()
    fid = model.getFrameId(spec.tool_frame)
    Q = [to_pinocchio_q(kin.chain, x) for x in XI[:2000]]

    def pin_fk():
        for q in Q:
            pin.framesForwardKinematics(model, data, q)
            data.oMf[fid].translation.copy()

    def pin_jac():
        for q in Q:
            pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)

    rows = [
        ("tool_pose (k_t, σ_t)", rate(lambda: kin.tool_pose(XI), B), rate(pin_fk, len(Q))),
        ("tool_jacobians", rate(lambda: kin.tool_jacobians(XI), B), rate(pin_jac, len(Q))),
        (f"sphere_centers (S = {kin.n_spheres})", rate(lambda: kin.sphere_centers(XI), B), float("nan")),
        ("clearance (2e)", rate(lambda: kin.clearance(XI), B), float("nan")),
    ]
    print(f"| quantity (batch {B}) | numpy batched [configs/s] | pinocchio loop [configs/s] |")
    print("|---|---:|---:|")
    for name, a, b in rows:
        print(f"| {name} | {a:,.0f} | {'–' if np.isnan(b) else f'{b:,.0f}'} |")


if __name__ == "__main__":
    main()
