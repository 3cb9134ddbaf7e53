"""timeparam/toppra: TOPP-RA on the same arclength spline and limits, the time-optimal reference.

TOPP-RA (Pham & Pham 2018) solves the same discretised problem as eq. (8): on a grid
s_0 < … < s_m, x_i = ṡ_i², piecewise-constant path acceleration u_i and
x_{i+1} = x_i + 2 u_i Δs_i, which is exactly the trapezoid + Euler pair (8d, 8e). With
``discretization = interpolation`` the acceleration constraint of stage i is also imposed
at s_{i+1} with u_i (TOPP-RA's default), with ``collocation`` only at s_i (eq. 8c).
"""
from __future__ import annotations

import functools
from typing import Any

import numpy as np

from propcover.core.registry import register
from propcover.plugins.timeparam.common import (TimeParamError, TimeParamParams, TimeParamStage,
                                                make_trajectory, prepare, solve_within_limits)
from propcover.plugins.timeparam.spline import ArclengthPath, Piece, consistent_time_law


@functools.lru_cache(maxsize=None)
def _toppra() -> tuple[Any, Any, type]:
    """(toppra.algorithm, toppra.constraint, the PiecePath class), imported on first use:
    toppra brings matplotlib.pyplot (0.4 s), which a run that only reads the cache never needs."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint
    from toppra.interpolator import AbstractGeometricPath

    ta.setup_logging("WARNING")

    class PiecePath(AbstractGeometricPath):
        """One spline piece as a TOPP-RA geometric path over its local arclength."""

        def __init__(self, piece: Piece, length: float) -> None:
            self._piece = piece
            self._length = float(length)

        def __call__(self, path_positions: Any, order: int = 0) -> np.ndarray:
            return self._piece.spline(np.asarray(path_positions, dtype=float), order)

        @property
        def dof(self) -> int:
            return int(self._piece.spline.c.shape[-1])

        @property
        def path_interval(self) -> np.ndarray:
            return np.array([0.0, self._length])

    return algo, constraint, PiecePath


def solve_toppra(ap: ArclengthPath, grids: list[np.ndarray], v: np.ndarray, a: np.ndarray,
                 discretization: str) -> list[np.ndarray]:
    """l̇ at every grid node of every piece, rest to rest, by TOPP-RA.

    ``v``, ``a``: the limits (n,), or per piece (P, n).
    """
    algo, constraint, PiecePath = _toppra()
    scheme = (constraint.DiscretizationType.Interpolation if discretization == "interpolation"
              else constraint.DiscretizationType.Collocation)
    V = np.broadcast_to(np.asarray(v, float), (len(ap.pieces), ap.n))
    Acc = np.broadcast_to(np.asarray(a, float), (len(ap.pieces), ap.n))
    out = []
    for k, (piece, g) in enumerate(zip(ap.pieces, grids)):
        pc_vel = constraint.JointVelocityConstraint(np.c_[-V[k], V[k]])
        pc_acc = constraint.JointAccelerationConstraint(np.c_[-Acc[k], Acc[k]], discretization_scheme=scheme)
        local = g - piece.l0
        local[-1] = max(local[-1], local[-2])
        instance = algo.TOPPRA([pc_vel, pc_acc], PiecePath(piece, local[-1]), gridpoints=local,
                               solver_wrapper="seidel")
        sdd, sd, _ = instance.compute_parameterization(0.0, 0.0)
        if sd is None or np.any(~np.isfinite(sd)):
            raise TimeParamError(f"TOPP-RA found no parameterisation of spline piece {k} "
                                 f"(segment {piece.segment}, {len(g)} grid nodes)")
        sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
        sd[0] = sd[-1] = 0.0
        out.append(sd)
    return out


@register
class ToppraTimeParam(TimeParamStage):
    """TOPP-RA time-optimal parameterisation along the arclength spline."""

    name = "toppra"
    version = "2"
    Params = TimeParamParams
    description = "TOPP-RA (reachability analysis) on the same spline and limits as eq. (8)"

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        path, robot = inputs["path"], inputs["robot"]
        ap, v, a, grids = prepare(path, robot, self.params)
        law, info = solve_within_limits(ap, grids, v, a, self.params,
                                        lambda gr, vv, aa: solve_toppra(ap, gr, vv, aa, self.params.discretization))
        traj = make_trajectory("toppra", path, robot, ap, law, self.params)
        ctx.note(f"TOPP-RA: {len(traj.t)} nodes in {len(ap.pieces)} pieces, duration {traj.duration_s:.2f} s; "
                 f"{info['refine_rounds']} grid refinement(s), {info['scaled_pieces']} piece(s) with scaled limits, "
                 f"worst ratio between nodes {info['worst_ratio']:.4f}")
        return {"trajectory": traj}
