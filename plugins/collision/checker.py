"""CollisionChecker: f_SDF, d_O(ξ), state validity and motion validity for any robot.

Shared API (other families rely on these names)::

    ck = CollisionChecker(model, robot)
    ck.sdf(points)            # (K,3) → (K,)  f_SDF of obstacles ∪ no-go (grid: trilinear)
    ck.d_O(XI)                # (B,n) → (B,)  min over spheres of f_SDF(centre) − radius
    ck.valid(XI)              # (B,n) → bool (B,): limits ∧ clearance (2e) ≥ d_safe ∧ d_O > 0
    ck.motion_valid(a, b)     # bool: the straight C-space segment a → b is valid
    ck.min_distance(XI)       # (B,) exact d_O with python-fcl (for verification)

A single configuration (n,) gives unbatched results.

P_R(ξ) are the robot's collision spheres (``RobotSpec.sphere_*``) placed by
``propcover.plugins.robot.kinematics.Kinematics.sphere_centers``. The tool's contact face
is left out of P_R by the robot family (it touches the blade by design), so d_O > 0 near
the blade relies on that choice: the spheres of the rest of the tool body still count.

Motion checks (resolution tied to the SDF). Let L_i bound how fast any sphere centre
moves per unit of ξ_i (estimated once per robot, see :meth:`lipschitz`). On a segment,
the sphere displacement between two samples t_k, t_{k+1} is at most
δ = Σ_i L_i |Δξ_i| (t_{k+1} − t_k). Since f_SDF is 1-Lipschitz, every sphere stays clear on
the whole sub-segment if d_O(t_k) + d_O(t_{k+1}) > δ. The segment is first sampled with
δ ≤ ``model.motion_step_m`` (all samples must be valid); sub-segments that fail the sum
test are bisected until δ ≤ ``model.motion_min_step_m``, where the plain sample check at
that resolution is accepted. So the certificate is continuous where clearance allows and
discrete at ``motion_min_step_m`` of sphere motion in tight spots.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.collision.geometry import ExactSDF, GridSDF
from propcover.plugins.scene.artifacts import RobotSpec

LIPSCHITZ_SAMPLES = 256  # random configurations used to estimate L_i
LIPSCHITZ_SAFETY = 1.25  # factor on the sampled maximum


class CollisionChecker:
    """Collision queries of ``robot`` against the obstacles of ``model`` (see module doc)."""

    def __init__(self, model: CollisionModel, robot: RobotSpec, kinematics: Any = None) -> None:
        if not isinstance(model, CollisionModel):
            raise InputError(f"CollisionChecker needs a CollisionModel, got {type(model).__name__}")
        self.model = model
        self.robot = robot
        self.n = len(robot.dof_names)
        self.radii = np.asarray(robot.sphere_radius, dtype=np.float32)
        self.d_safe = float(robot.d_safe_m)
        self._kin = kinematics
        self._grid = GridSDF(model.grid_origin, model.spacing_m, model.grid) if model.method == "sdf_grid" else None
        self._exact: ExactSDF | None = None
        self._lip: np.ndarray | None = None
        self.states_checked = 0  # configurations evaluated by valid()/motion_valid() (for benchmarks)

    # ------------------------------------------------------------------ helpers
    @property
    def kin(self) -> Any:
        """The robot's batched kinematics (imported on first use)."""
        if self._kin is None:
            from propcover.plugins.robot.kinematics import Kinematics

            self._kin = Kinematics(self.robot)
        return self._kin

    def _exact_sdf(self) -> ExactSDF:
        if self._exact is None:
            m = self.model
            self._exact = ExactSDF(m.vertices, m.faces, m.watertight, m.no_go)
        return self._exact

    @staticmethod
    def _batch(XI: np.ndarray) -> tuple[np.ndarray, bool]:
        X = np.asarray(XI, dtype=np.float64)
        return (X[None, :], True) if X.ndim == 1 else (X, False)

    # ------------------------------------------------------------------ point queries
    def sdf(self, points: np.ndarray) -> np.ndarray:
        """f_SDF [m] at ``points`` (K,3): trilinear on the grid, or exact for an fcl model."""
        if self._grid is not None:
            return self._grid(points)
        return self.exact_sdf(points)

    def exact_sdf(self, points: np.ndarray) -> np.ndarray:
        """Exact f_SDF [m] (float64): fcl point-mesh distance, Open3D occupancy sign, no-go analytic."""
        return self._exact_sdf()(points)

    def sphere_clearance(self, centers: np.ndarray, radii: np.ndarray | None = None, exact: bool = False) -> np.ndarray:
        """f_SDF(centre) − radius for world spheres: centres (..., S, 3) → (..., S)."""
        c = np.asarray(centers)
        r = self.radii if radii is None else np.asarray(radii, dtype=np.float32)
        flat = c.reshape(-1, 3)
        vals = self.exact_sdf(flat) if exact else self.sdf(flat)
        return vals.reshape(c.shape[:-1]) - (r.astype(vals.dtype) if exact else r)

    # ------------------------------------------------------------------ configuration queries
    def d_O(self, XI: np.ndarray) -> np.ndarray:
        """d_O(ξ) = min over P_R(ξ) of f_SDF − radius [m]: (B,n) → (B,), (n,) → float."""
        X, single = self._batch(XI)
        d = self.sphere_clearance(self.kin.sphere_centers(X)).min(axis=1)
        return float(d[0]) if single else d

    def min_distance(self, XI: np.ndarray) -> np.ndarray:
        """Exact d_O(ξ) [m] with python-fcl (any model kind): (B,n) → (B,) float64."""
        X, single = self._batch(XI)
        d = self.sphere_clearance(self.kin.sphere_centers(X), exact=True).min(axis=1)
        return float(d[0]) if single else d

    def evaluate(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(valid (B,), d_O (B,)) in one batched kinematics pass."""
        X, _ = self._batch(XI)
        self.states_checked += len(X)
        kin = self.kin
        finite = np.all(np.isfinite(X), axis=1)
        X = np.where(finite[:, None], X, np.asarray(self.robot.home, float)[None, :])
        both = getattr(kin, "sphere_centers_and_clearance", None)  # one FK pass, if the robot family offers it
        if both is not None and self.robot.floating_base:
            centers, clear = both(X)
        else:
            centers = kin.sphere_centers(X)
            clear = kin.clearance(X) if self.robot.floating_base else None
        d = self.sphere_clearance(centers).min(axis=1)
        ok = finite & kin.within_limits(X) & (d > 0)
        if clear is not None:
            ok &= clear >= self.d_safe
        return ok, d

    def valid(self, XI: np.ndarray) -> np.ndarray:
        """Within limits ∧ clearance (2e) ≥ d_safe ∧ d_O > 0: (B,n) → bool (B,), (n,) → bool."""
        X, single = self._batch(XI)
        ok, _ = self.evaluate(X)
        return bool(ok[0]) if single else ok

    # ------------------------------------------------------------------ motions
    def lipschitz(self) -> np.ndarray:
        """L (n,): bound on any sphere centre's speed per unit of each ξ_i [m per m|rad].

        Estimated by central differences of sphere_centers at random configurations within
        the limits (a fixed seed), times LIPSCHITZ_SAFETY. Translations give exactly 1.
        """
        if self._lip is None:
            rng = np.random.default_rng(12345)
            lo = np.asarray(self.robot.pos_lower, float)
            hi = np.asarray(self.robot.pos_upper, float)
            lo = np.where(np.isfinite(lo), lo, -np.pi)
            hi = np.where(np.isfinite(hi), hi, np.pi)
            X = rng.uniform(lo, hi, size=(LIPSCHITZ_SAMPLES, self.n))
            eps = 1e-5
            E = np.eye(self.n) * eps
            Xp = (X[:, None, :] + E[None]).reshape(-1, self.n)
            Xm = (X[:, None, :] - E[None]).reshape(-1, self.n)
            cp = self.kin.sphere_centers(Xp)
            cm = self.kin.sphere_centers(Xm)
            speed = np.linalg.norm(cp - cm, axis=-1) / (2 * eps)  # (B*n, S)
            self._lip = LIPSCHITZ_SAFETY * speed.reshape(LIPSCHITZ_SAMPLES, self.n, -1).max(axis=(0, 2))
        return self._lip

    def sphere_travel(self, xi_a: np.ndarray, xi_b: np.ndarray) -> float:
        """Upper bound [m] on the distance any sphere centre travels on the segment a → b."""
        return float(self.lipschitz() @ np.abs(np.asarray(xi_b, float) - np.asarray(xi_a, float)))

    def motion_samples(self, xi_a: np.ndarray, xi_b: np.ndarray, step_m: float | None = None) -> np.ndarray:
        """Configurations (N+1, n) on a → b with sphere travel ≤ ``step_m`` between neighbours."""
        a, b = np.asarray(xi_a, float), np.asarray(xi_b, float)
        step = self.model.motion_step_m if step_m is None else step_m
        N = max(1, int(np.ceil(self.sphere_travel(a, b) / step)))
        t = np.linspace(0.0, 1.0, N + 1)
        return a + t[:, None] * (b - a)

    def motion_valid(self, xi_a: np.ndarray, xi_b: np.ndarray) -> bool:
        """True if the straight C-space segment a → b is valid (see the module doc)."""
        a, b = np.asarray(xi_a, float), np.asarray(xi_b, float)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            return False
        travel = self.sphere_travel(a, b)
        N = max(1, int(np.ceil(travel / self.model.motion_step_m)))
        t = np.linspace(0.0, 1.0, N + 1)
        ok, d = self.evaluate(a + t[:, None] * (b - a))
        if not ok.all():
            return False
        delta = travel / N
        bad = d[:-1] + d[1:] <= delta
        ta, tb, da, db = t[:-1][bad], t[1:][bad], d[:-1][bad], d[1:][bad]
        while len(ta):
            if delta <= self.model.motion_min_step_m * (1 + 1e-9):
                return True  # discrete check at the finest resolution passed
            tm = 0.5 * (ta + tb)
            okm, dm = self.evaluate(a + tm[:, None] * (b - a))
            if not okm.all():
                return False
            delta *= 0.5
            ta, tb = np.concatenate([ta, tm]), np.concatenate([tm, tb])
            da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
            keep = da + db <= delta
            ta, tb, da, db = ta[keep], tb[keep], da[keep], db[keep]
        return True

    def path_valid(self, path: np.ndarray) -> bool:
        """Every segment of a waypoint path (K,n) is motion_valid."""
        P = np.asarray(path, float)
        if P.ndim != 2 or len(P) == 0:
            return False
        if len(P) == 1:
            return bool(self.valid(P[0]))
        return all(self.motion_valid(P[k], P[k + 1]) for k in range(len(P) - 1))
