"""Shared parts of the timeparam plugins: params, limits, the output Trajectory, exports."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError, InputError, PropcoverError
from propcover.core.params import param
from propcover.plugins.assembly.artifacts import CSpacePath
from propcover.plugins.scene.artifacts import RobotSpec
from propcover.plugins.timeparam.artifacts import Trajectory
from propcover.plugins.timeparam.spline import (ArclengthPath, TimeLaw, build_arclength_path,
                                                evaluate, sample_nodes)


class TimeParamError(PropcoverError):
    """The path could not be time-parameterised (solver failure, inconsistent limits)."""


@dataclass
class TimeParamParams:
    """Params shared by every timeparam plugin (same spline, grid and limits)."""

    rate_hz: float = param(50.0, gt=0.0, help="rate of the uniformly resampled copy (t_u, xi_u, …) [Hz]")
    limit_scale: float = param(1.0, gt=0.0, le=1.0,
                               help="plan with limit_scale × the robot's velocity/acceleration limits")
    discretization: str = param("interpolation", choices=("collocation", "interpolation"),
                                help="collocation: eq. (8c) at each node only (the paper); interpolation: "
                                     "also at the end of each interval with that interval's l̈ "
                                     "(TOPP-RA's default; keeps the left limits of ξ̈ within bounds)")
    grid_subdivide: int = param(1, ge=1, help="grid nodes per path step (1 = the path points, as in the paper)")
    stop_angle_deg: float = param(60.0, gt=0.0, le=180.0,
                                  help="stop (l̇ = 0) and start a new spline piece where the path turns "
                                       "by more than this in C-space; 180 = only at segment joints")
    metric_weights: list[float] = param([], help="diagonal of the arclength metric A (empty = identity)")
    min_step: float = param(1e-9, gt=0.0, help="drop path steps shorter than this in the metric A")

    def validate(self, where: str) -> None:
        if any(w <= 0 for w in self.metric_weights):
            raise ConfigError(f"{where}.metric_weights must be positive, got {self.metric_weights}")


def check_robot(path: CSpacePath, robot: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
    """The robot's (vel_max, acc_max) after checking they match the path's DOFs."""
    n = np.asarray(path.xi).shape[1]
    if list(robot.dof_names) != list(path.dof_names):
        raise InputError(f"path DOFs {list(path.dof_names)} differ from the robot's {list(robot.dof_names)}")
    v = np.asarray(robot.vel_max, dtype=float)
    a = np.asarray(robot.acc_max, dtype=float)
    for name, arr in (("vel_max", v), ("acc_max", a)):
        if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise InputError(f"robot.{name} must be {n} positive finite numbers, got {arr.tolist()}")
    return v, a


def prepare(path: CSpacePath, robot: RobotSpec, p: TimeParamParams) -> tuple[ArclengthPath, np.ndarray,
                                                                              np.ndarray, list[np.ndarray]]:
    """Spline + the planner's limits + per-piece grids."""
    v, a = check_robot(path, robot)
    w = np.asarray(p.metric_weights, dtype=float) if p.metric_weights else None
    ap = build_arclength_path(path, metric_weights=w, stop_angle_deg=p.stop_angle_deg, min_step=p.min_step)
    return ap, p.limit_scale * v, p.limit_scale * a, ap.grid(p.grid_subdivide)


def velocity_profile(ap: ArclengthPath, grids: list[np.ndarray], v: np.ndarray, a: np.ndarray,
                     share: float = 0.5) -> list[np.ndarray]:
    """A feasible, slower-than-optimal l̇ per piece: the NLP's default initial guess.

    Bounds l̇² by the velocity limits and by ``share`` of each acceleration limit spent on
    the curvature term |S''| l̇², then limits the path acceleration to the other share of
    the acceleration limits with one forward and one backward pass (rest to rest).
    """
    out = []
    for p, g in zip(ap.pieces, grids):
        s1 = np.abs(p.eval(g, 1)) + 1e-12
        s2 = np.abs(p.eval(g, 2)) + 1e-12
        x_max = np.minimum(np.min((v / s1) ** 2, axis=1), np.min(share * a / s2, axis=1))
        u = (1.0 - share) * np.min(a / s1, axis=1)
        dl = np.diff(g)
        x = x_max.copy()
        x[0] = x[-1] = 0.0
        for i in range(len(dl)):  # forward: accelerate at most u
            x[i + 1] = min(x[i + 1], x[i] + 2.0 * u[i] * dl[i])
        for i in range(len(dl) - 1, -1, -1):  # backward: decelerate at most u
            x[i] = min(x[i], x[i + 1] + 2.0 * u[i + 1] * dl[i])
        out.append(np.sqrt(np.maximum(x, 0.0)))
    return out


def make_trajectory(method: str, path: CSpacePath, robot: RobotSpec, ap: ArclengthPath, law: TimeLaw,
                    p: TimeParamParams) -> Trajectory:
    """Sample the time law at its nodes and uniformly at ``rate_hz`` into a Trajectory."""
    nodes = sample_nodes(ap, law)
    kinds = list(path.segment_kind)
    piece_seg = np.array([pc.segment for pc in ap.pieces], dtype=np.int64)
    seg_of_interval = piece_seg[nodes.piece]
    contact_interval = np.array([kinds[s] == "contact" for s in seg_of_interval])
    knot_rows = np.where(nodes.knot >= 0, ap.rows[np.maximum(nodes.knot, 0)], -1)
    # A node is in contact if the interval it starts or ends is a contact interval, or it is
    # a knot on a contact segment (a contact segment of one configuration has no interval).
    prev_contact = np.concatenate([[False], contact_interval[:-1]])
    knot_contact = np.where(nodes.knot >= 0, ap.contact[np.maximum(nodes.knot, 0)], False)
    contact = (contact_interval & (np.arange(len(nodes.t)) < len(nodes.t) - 1)) | prev_contact | knot_contact

    duration = float(nodes.t[-1])
    m = int(np.floor(duration * p.rate_hz + 1e-9)) + 1
    t_u = np.arange(m) / p.rate_hz
    if t_u[-1] < duration - 1e-12:
        t_u = np.append(t_u, duration)
    xi_u, xd_u, xdd_u, iu = evaluate(ap, nodes, t_u)
    contact_u = contact_interval[iu]
    return Trajectory(
        method=method, dof_names=list(path.dof_names), t=nodes.t, xi=nodes.xi, xi_dot=nodes.xi_dot,
        xi_ddot=nodes.xi_ddot, contact=contact.astype(np.int8), segment=seg_of_interval,
        knot=knot_rows.astype(np.int64), l=nodes.l, l_dot=nodes.l_dot, l_ddot=nodes.l_ddot,
        piece=nodes.piece, duration_s=duration, rate_hz=float(p.rate_hz), t_u=t_u, xi_u=xi_u,
        xi_dot_u=xd_u, xi_ddot_u=xdd_u, contact_u=contact_u.astype(np.int8),
        floating_base=bool(robot.floating_base), vehicle_frame=str(robot.vehicle_frame),
        pos_lower=np.asarray(robot.pos_lower, dtype=float), pos_upper=np.asarray(robot.pos_upper, dtype=float),
        vel_max=np.asarray(robot.vel_max, dtype=float), acc_max=np.asarray(robot.acc_max, dtype=float),
        limit_scale=float(p.limit_scale),
    )


def export_trajectory(outputs: dict[str, Any], folder: Path) -> list[Path]:
    """trajectory.mcap, trajectory.csv, scene/limits.json and the profile plots."""
    from propcover.plugins.exporters.trajectory import export_all

    return export_all(outputs["trajectory"], folder)


def log_trajectory(outputs: dict[str, Any], rec: Any, path: str) -> None:
    """ξ, ξ̇ per DOF and the contact flag as rerun time series over sim_time."""
    from propcover.plugins.exporters.rerun_playback import log_profiles

    log_profiles(rec, path, outputs["trajectory"])
