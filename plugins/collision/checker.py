"""CollisionChecker: f_SDF, d_O(ξ), state validity and motion validity for any robot.

Shared API (other families rely on these names)::

    ck = CollisionChecker(model, robot)
    ck.sdf(points)            # (K,3) → (K,)  f_SDF of obstacles ∪ no-go (grid: trilinear)
    ck.d_O(XI)                # (B,n) → (B,)  min over spheres of f_SDF(centre) − radius (banded exact)
    ck.valid(XI)              # (B,n) → bool (B,): limits ∧ clearance (2e) ≥ d_safe + δ ∧ d_O > δ
                              #   ∧ self-collision gap > δ (robots with ``self_pairs``)
    ck.motion_valid(a, b)     # bool: the straight C-space segment a → b is valid
    ck.motions_valid(A, B)    # (B,n), (B,n) → bool (B,): motion_valid of each segment, batched
    ck.path_valid(P)          # (K,n) → bool: every segment of a waypoint path is valid
    ck.min_distance(XI)       # (B,) exact d_O with python-fcl (for verification)

A single configuration (n,) gives unbatched results.

Exact where it matters (the band). The trilinear grid value g of a 1-Lipschitz signed
distance f is off by at most ``e = √3/2·h`` (the weighted distance of a point to its
cell's corners), so a sphere whose grid clearance ``g − r`` exceeds the band
``exact_band_m = max(model.grid_error_m, √3/2·h) + EXACT_BAND_SLACK_M`` is certainly clear
(exact > slack), and its grid value is kept. Every other sphere (within the band, or in
collision, or outside the grid box where the grid is only a lower bound) is answered
exactly: Open3D ``compute_distance`` to all triangles, sign from the occupancy of each
watertight mesh (the sign logic of the grid build and of the verifier's exact SDF), the
analytic no-go distance, minus the radius (a centre outside every mesh's bounding box whose
no-go distance is below its box distance takes the no-go value without the mesh query: the
same number, see ``geometry.exact_signed_distance``). This matches :meth:`min_distance` (python-fcl)
to float32 rounding (~1e-6 m), so the planner accepts no configuration whose exact d_O is
≤ 0, even with tool-body spheres a few millimetres from the blade (a plain margin of the
grid error could not keep those valid). ``sphere_clearance`` answers per sphere this way;
``d_O``/``valid``/``evaluate`` also skip the exact query for configurations that are
certainly in collision (a sphere with ``g − r < −band`` inside the grid box): their d_O is
that grid value (negative, within e of the exact).

P_R(ξ) are the robot's collision spheres (``RobotSpec.sphere_*``) placed by
``propcover.plugins.robot.kinematics.Kinematics.sphere_centers``. The tool's contact face
is left out of P_R by the robot family (it touches the blade by design), so d_O > 0 near
the blade relies on that choice: the spheres of the rest of the tool body still count.

Motion checks (resolution tied to the SDF). Let L_i bound how fast any sphere centre
moves per unit of ξ_i (estimated once per robot, see :meth:`lipschitz`). On a segment,
the sphere displacement between two samples t_k, t_{k+1} is at most
δ = Σ_i L_i |Δξ_i| (t_{k+1} − t_k). Since f_SDF is 1-Lipschitz, every sphere stays clear on
the whole sub-segment if ℓ(t_k) + ℓ(t_{k+1}) > δ, where ℓ ≤ d_O is the certified lower
bound of :meth:`evaluate_bounds` (exact values in the band, grid values minus their
worst-case error above it). The segment is first sampled with
δ ≤ ``model.motion_step_m`` (all samples must be valid); sub-segments that fail the sum
test are bisected until δ ≤ ``model.motion_min_step_m``, where the plain sample check at
that resolution is accepted. So the certificate is continuous where clearance allows and
discrete at ``motion_min_step_m`` of sphere motion in tight spots. The samples are evaluated
coarse first (every ``MOTION_COARSE_STRIDE``-th, then the rest of the segments still valid),
so a failing motion is mostly decided from an eighth of them; the answer and the count of
states checked are those of evaluating all.

Self-collision (``RobotSpec.self_pairs``, see ``robot/self_collision.py``): a state is valid
only if every listed pair of spheres keeps a gap ‖c_i − c_j‖ − r_i − r_j > δ. The gap of a
pair changes by at most 2δ_s when each sphere moves by δ_s, so the motion certificate
takes δ + (gap − δ)/2 as the state's bound beside the obstacle bound.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.collision.geometry import ExactSDF, MeshSDF, exact_signed_distance, mesh_boxes
from propcover.plugins.robot.artifacts import RobotSpec

LIPSCHITZ_SAMPLES = 256  # random configurations used to estimate L_i
LIPSCHITZ_SAFETY = 1.25  # factor on the sampled maximum
EXACT_BAND_SLACK_M = 1e-3  # added to the grid's worst-case error to give the exact band [m]
MOTION_BLOCK_STATES = 200_000  # sampled states per batched evaluation of motions_valid (memory bound)
MOTION_COARSE_STRIDE = 8  # a motion's samples are evaluated every 8th first: a failing one is found early
SELF_BROAD_M = 0.05  # bodies whose bounding spheres are farther apart skip the sphere-pair self check [m]
OCCUPANCY_RAYS = 3  # rays per inside test of the exact query (as ExactSDF, the verifier's)


def grid_error_bound(model: CollisionModel) -> float:
    """Worst-case |grid − exact| [m] of the model's f_SDF: max(measured, √3/2·h); 0 for fcl.

    √3/2·h bounds trilinear interpolation of any 1-Lipschitz function from exact node
    values (the interpolant is a convex combination of values at corners within that
    distance, weighted so that the mean distance is at most √3/2·h).
    """
    if model.method != "sdf_grid":
        return 0.0
    return max(float(model.grid_error_m), 0.5 * np.sqrt(3.0) * float(model.spacing_m))


class CollisionChecker:
    """Collision queries of ``robot`` against the obstacles of ``model`` (see module doc)."""

    def __init__(self, model: CollisionModel, robot: RobotSpec, kinematics: Any = None,
                 exact_band_m: float | None = None) -> None:
        from propcover.plugins.collision.model import layered_sdf

        if not isinstance(model, CollisionModel):
            raise InputError(f"CollisionChecker needs a CollisionModel, got {type(model).__name__}")
        self.model = model
        self.robot = robot
        self.n = len(robot.dof_names)
        self.radii = np.asarray(robot.sphere_radius, dtype=np.float32)
        self.d_safe = float(robot.d_safe_m)
        #: planning margin δ: valid states keep d_O > δ and clearance ≥ d_safe + δ (see CollisionModel)
        self.margin_m = float(getattr(model, "planning_margin_m", 0.0))
        self._kin = kinematics
        self._grid = layered_sdf(model) if model.method == "sdf_grid" else None
        #: worst-case |grid − exact| [m] (0 without a grid): grid values are within this of the truth
        self.grid_error_bound_m = grid_error_bound(model)
        floor = self.grid_error_bound_m + EXACT_BAND_SLACK_M
        if exact_band_m is not None and not exact_band_m >= floor:
            raise InputError(f"exact_band_m = {exact_band_m} m is below the grid's worst-case error + slack "
                             f"{floor:.4g} m: grid values there could hide a collision")
        #: spheres with coarse-grid clearance ≤ this [m] are answered exactly (inf without a grid: all
        #: exact); inside the fine grid the band is its own error bound + slack (unless given)
        self.exact_band_m = (float(exact_band_m) if exact_band_m is not None else floor) if self._grid else np.inf
        self._band_given = exact_band_m is not None
        if self._grid is not None:
            self._box_lo, self._box_hi = model.grid_box()
        self._exact: ExactSDF | None = None
        self._mesh: MeshSDF | None = None
        self._mesh_boxes: np.ndarray | None = None  # the meshes' bounding boxes (a bound that skips queries)
        self.exact_queries = 0  # sphere centres answered exactly by the banded query (for benchmarks)
        self._lip: np.ndarray | None = None
        #: configurations checked by valid()/motion_valid(): the planners' budget unit. A motion
        #: counts all its samples, also those its early failure spared evaluating (_samples_valid)
        self.states_checked = 0
        pairs = robot.self_pairs
        #: (P, 2) sphere pairs kept apart (self-collision), or None: no self check
        self.self_pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2) if pairs is not None and len(pairs) else None
        self._self_bodies: list | None = None
        self._self_pick: dict = {}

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

    def _near_sdf(self, points: np.ndarray) -> np.ndarray:
        """Exact f_SDF [m] (float64) with Open3D: batched, for the band (same values as exact_sdf)."""
        if self._mesh is None:
            m = self.model
            self._mesh = MeshSDF(m.vertices, m.faces, m.watertight, occupancy_rays=OCCUPANCY_RAYS)
            self._mesh_boxes = mesh_boxes(m.vertices)
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        self.exact_queries += len(p)
        return exact_signed_distance(p, self._mesh, self.model.no_go, self._mesh_boxes)

    def _grid_lookup(self, flat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(grid f_SDF (K,) float32, its error bound (K,), the exact band (K,)) at points (K, 3)."""
        g, err = self._grid(flat)
        band = np.full(len(g), self.exact_band_m) if self._band_given else err + EXACT_BAND_SLACK_M
        return g, err, band

    def _in_box(self, points: np.ndarray) -> np.ndarray:
        """True where points (K,3) lie inside the grid box (where grid values are two-sided)."""
        return np.all((points >= self._box_lo) & (points <= self._box_hi), axis=1)

    @staticmethod
    def _batch(XI: np.ndarray) -> tuple[np.ndarray, bool]:
        X = np.asarray(XI, dtype=np.float64)
        return (X[None, :], True) if X.ndim == 1 else (X, False)

    # ------------------------------------------------------------------ point queries
    def sdf(self, points: np.ndarray) -> np.ndarray:
        """f_SDF [m] at ``points`` (K,3): trilinear on the grids, or exact for an fcl model."""
        if self._grid is not None:
            return self._grid(points)[0]
        return self.exact_sdf(points)

    def exact_sdf(self, points: np.ndarray) -> np.ndarray:
        """Exact f_SDF [m] (float64): fcl point-mesh distance, Open3D occupancy sign, no-go analytic."""
        return self._exact_sdf()(points)

    def sphere_clearance(self, centers: np.ndarray, radii: np.ndarray | None = None, exact: bool = False,
                         grid_only: bool = False) -> np.ndarray:
        """f_SDF(centre) − radius for world spheres: centres (..., S, 3) → (..., S) [m].

        Default: banded (grid value where it exceeds ``exact_band_m``, exact elsewhere, see
        the module doc), float64. ``exact=True``: python-fcl for every sphere (the
        verifier's reference). ``grid_only=True``: the plain trilinear grid (float32).
        """
        c = np.asarray(centers)
        r = self.radii if radii is None else np.asarray(radii, dtype=np.float32)
        flat = c.reshape(-1, 3)
        if exact:
            vals = self.exact_sdf(flat)
            return vals.reshape(c.shape[:-1]) - r.astype(vals.dtype)
        if grid_only:
            return self.sdf(flat).reshape(c.shape[:-1]) - r
        rr = np.broadcast_to(r.astype(np.float64), c.shape[:-1]).reshape(-1)
        if self._grid is None:
            return (self._near_sdf(flat) - rr).reshape(c.shape[:-1])
        g, _, band = self._grid_lookup(flat)
        g = g.astype(np.float64) - rr
        need = self._needs_exact(flat, g, band)
        if need.any():
            g[need] = self._near_sdf(flat[need]) - rr[need]
        return g.reshape(c.shape[:-1])

    def _needs_exact(self, flat: np.ndarray, g: np.ndarray, band: np.ndarray) -> np.ndarray:
        """Spheres (flat) whose grid clearance ``g`` cannot be trusted: ≤ band, except deep
        inside obstacles within the grid box (g < −band there means certainly colliding)."""
        need = g <= band
        deep = np.flatnonzero(g < -band)
        if len(deep):
            need[deep[self._in_box(flat[deep])]] = False
        return need

    # ------------------------------------------------------------------ configuration queries
    def d_O(self, XI: np.ndarray) -> np.ndarray:
        """d_O(ξ) = min over P_R(ξ) of f_SDF − radius [m], banded exact: (B,n) → (B,), (n,) → float."""
        X, single = self._batch(XI)
        d, _ = self._d_O_from_centers(self.kin.sphere_centers(X))
        return float(d[0]) if single else d

    def _d_O_from_centers(self, centers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d_O (B,), certified lower bound (B,)) from sphere centres (B,S,3), float64.

        Spheres above the band keep their grid value (within ``grid_error_bound_m`` of the
        truth; the lower bound subtracts it); the rest are exact, unless the configuration
        is certainly in collision anyway (a sphere with g − r < −band inside the grid box).
        """
        B, S = centers.shape[:2]
        flat = centers.reshape(-1, 3)
        if self._grid is None:
            d = (self._near_sdf(flat).reshape(B, S) - self.radii).min(axis=1)
            return d, d
        g, err, band = (a.reshape(B, S) for a in self._grid_lookup(flat))
        g = g - self.radii  # float32
        near = g <= band
        rows = np.flatnonzero(near.any(axis=1))
        if not len(rows):  # every sphere certainly clear: the grid answers
            d = g.min(axis=1).astype(np.float64)
            return d, (g - err).min(axis=1)
        d = np.where(near, np.inf, g).min(axis=1).astype(np.float64)  # far spheres only
        lower = np.where(near, np.inf, g - err).min(axis=1)
        gr = g[rows]
        deep = gr < -band[rows]
        drows = np.flatnonzero(deep.any(axis=1))
        if len(drows):  # a sphere deep inside an obstacle within the grid: certainly in collision
            dr, ds = np.nonzero(deep[drows])
            sure = self._in_box(centers[rows[drows[dr]], ds])
            hit = np.zeros(len(rows), dtype=bool)
            hit[drows[dr[sure]]] = True
            hit_rows = rows[hit]
            d[hit_rows] = g[hit_rows].min(axis=1)
            lower[hit_rows] = (g[hit_rows] - err[hit_rows]).min(axis=1)
            rows = rows[~hit]
        if len(rows):
            rs, ss = np.nonzero(near[rows])
            k = rows[rs]
            ex = self._near_sdf(centers[k, ss]) - self.radii[ss].astype(np.float64)
            np.minimum.at(d, k, ex)
            np.minimum.at(lower, k, ex)
        return d, lower

    def _self_groups(self) -> list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray, float]]:
        """Per pair of rigid bodies in ``self_pairs``: (the two bodies, their sphere indices (nA,), (nB,),
        the radius sums (nA, nB) of their checked sphere pairs, −inf for pairs not checked (their gap is +inf), the
        sum of the two bodies' bounding radii about the mean of their sphere centres)."""
        if self._self_bodies is None:
            from propcover.plugins.robot.self_collision import sphere_bodies

            body = sphere_bodies(self.robot.sphere_frame, self.kin.chain)
            r = self.radii.astype(np.float64)
            # each body's bounding sphere about the mean of its sphere centres (a rigid image of it)
            X = self.kin.sphere_centers(np.asarray(self.robot.home, float)[None])[0]
            members = {int(b): np.flatnonzero(body == b) for b in np.unique(body)}
            radius = {b: float(np.max(np.linalg.norm(X[m] - X[m].mean(axis=0), axis=1) + r[m])) for b, m in members.items()}
            groups: dict[tuple[int, int], list[tuple[int, int]]] = {}
            for i, j in self.self_pairs.tolist():
                a, b = int(body[i]), int(body[j])
                groups.setdefault((a, b) if a < b else (b, a), []).append((i, j) if a < b else (j, i))
            out = []
            for (a, b), ps in sorted(groups.items()):
                ma, mb = members[a], members[b]
                rsum = np.full((len(ma), len(mb)), -np.inf)  # pairs not checked: a gap of +inf
                pa, pb = np.array(ps).T
                ia, ib = np.searchsorted(ma, pa), np.searchsorted(mb, pb)
                rsum[ia, ib] = r[pa] + r[pb]
                out.append((a, b, ma, mb, rsum, radius[a] + radius[b]))
            self._self_bodies = out
            # each body's spheres as a slice where they are contiguous (a view, no gather)
            self._self_pick = {b: (slice(int(m[0]), int(m[-1]) + 1) if np.all(np.diff(m) == 1) else m)
                               for b, m in members.items() if any(b in g[:2] for g in out)}
        return self._self_bodies

    def self_distance(self, centers: np.ndarray) -> np.ndarray | None:
        """Self-collision gap [m] from sphere centres (B, S, 3) (B,), or None when the robot has
        no pairs to check: the min over ``self_pairs`` of ‖c_i − c_j‖ − r_i − r_j where two
        bodies' bounding spheres come within ``SELF_BROAD_M``; elsewhere the gap of the two
        bounding spheres (≥ SELF_BROAD_M, a lower bound of their pairs')."""
        if self.self_pairs is None:
            return None
        C = np.asarray(centers, dtype=np.float64)
        out = np.full(C.shape[0], np.inf)
        groups = self._self_groups()
        pick = self._self_pick
        mean = {body: C[:, m].mean(axis=1) for body, m in pick.items()}  # bounding-sphere centres, once per call
        for a, b, _, _, rsum, rbody in groups:
            gap = np.linalg.norm(mean[a] - mean[b], axis=1) - rbody
            close = gap < SELF_BROAD_M
            np.minimum(out, np.where(close, np.inf, gap), out=out)  # far bodies: their bound (≥ SELF_BROAD_M)
            if close.all():
                A, Bc = C[:, pick[a]], C[:, pick[b]]
                near = slice(None)
            else:
                near = np.flatnonzero(close)
                if not len(near):
                    continue
                Cn = C[near]
                A, Bc = Cn[:, pick[a]], Cn[:, pick[b]]
            d2 = np.einsum("bik,bik->bi", A, A)[:, :, None] + np.einsum("bjk,bjk->bj", Bc, Bc)[:, None, :] \
                - 2.0 * (A @ Bc.transpose(0, 2, 1))  # (b, nA, nB): one batched product, no pair gather
            g = np.sqrt(np.maximum(d2, 0.0)) - rsum
            out[near] = np.minimum(out[near], g.reshape(len(g), -1).min(axis=1))
        return out

    def min_distance(self, XI: np.ndarray) -> np.ndarray:
        """Exact d_O(ξ) [m] with python-fcl (any model kind): (B,n) → (B,) float64."""
        X, single = self._batch(XI)
        d = self.sphere_clearance(self.kin.sphere_centers(X), exact=True).min(axis=1)
        return float(d[0]) if single else d

    def evaluate(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(valid (B,), d_O (B,)) in one batched kinematics pass."""
        ok, d, _ = self.evaluate_bounds(XI)
        return ok, d

    def evaluate_bounds(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(valid (B,), d_O (B,), lower (B,)): ``lower`` ≤ the exact d_O (grid values minus
        their worst-case error; exact values as they are), for motion certificates. With
        self-collision pairs, valid also needs every pair's gap > δ, and ``lower`` is at most
        δ + (gap − δ)/2 (both spheres of a pair move: see the module doc)."""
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
        d, lower = self._d_O_from_centers(centers)
        ok = finite & kin.within_limits(X) & (d > self.margin_m)
        d_self = self.self_distance(centers)
        if d_self is not None:  # two spheres approach at up to twice a sphere's travel: half the gap certifies
            ok &= d_self > self.margin_m
            lower = np.minimum(lower, self.margin_m + 0.5 * (d_self - self.margin_m))
        if clear is not None:
            ok &= clear >= self.d_safe + self.margin_m
        return ok, d, lower

    def valid(self, XI: np.ndarray) -> np.ndarray:
        """Within limits ∧ clearance (2e) ≥ d_safe + δ ∧ d_O > δ (δ = planning margin):
        (B,n) → bool (B,), (n,) → bool."""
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
        a = np.asarray(xi_a, float).reshape(1, -1)
        b = np.asarray(xi_b, float).reshape(1, -1)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            return False
        return bool(self._motions_valid_block(a, b, self._travel(a, b))[0])

    def path_valid(self, path: np.ndarray) -> bool:
        """Every segment of a waypoint path (K,n) is motion_valid (checked in growing batches)."""
        P = np.asarray(path, float)
        if P.ndim != 2 or len(P) == 0:
            return False
        if len(P) == 1:
            return bool(self.valid(P[0]))
        start, size = 0, 4
        while start < len(P) - 1:  # blocks of 4, 8, 16, ... segments: batched, yet it stops at an early failure
            stop = min(len(P) - 1, start + size)
            if not self.motions_valid(P[start:stop], P[start + 1:stop + 1]).all():
                return False
            start, size = stop, 2 * size
        return True

    def motions_valid(self, XA: np.ndarray, XB: np.ndarray) -> np.ndarray:
        """:meth:`motion_valid` for a batch of segments (B, n) → bool (B,), the same answers,
        with the states of all segments evaluated together, in blocks of at most
        ``MOTION_BLOCK_STATES`` sampled states (bounded memory)."""
        XA = np.asarray(XA, dtype=np.float64)
        XB = np.asarray(XB, dtype=np.float64)
        B = XA.shape[0]
        if B == 0:
            return np.zeros(0, dtype=bool)
        travel = self._travel(XA, XB)
        counts = np.maximum(1, np.ceil(travel / self.model.motion_step_m)) + 1
        out = np.zeros(B, dtype=bool)
        start = 0
        while start < B:
            total = np.cumsum(counts[start:])
            stop = start + max(1, int(np.searchsorted(total, MOTION_BLOCK_STATES, side="right")))
            out[start:stop] = self._motions_valid_block(XA[start:stop], XB[start:stop], travel[start:stop])
            start = stop
        return out

    def _travel(self, XA: np.ndarray, XB: np.ndarray) -> np.ndarray:
        """:meth:`sphere_travel` of each segment (B,), bit for bit (0 where a row is not finite)."""
        L = self.lipschitz()
        D = np.abs(XB - XA)
        return np.array([float(L @ d) if np.all(np.isfinite(d)) else 0.0 for d in D])

    def _samples_valid(self, X: np.ndarray, seg: np.ndarray, k: np.ndarray, N: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
        """(valid, certified lower bound) of the motion samples X (K, n) of segments ``seg`` (k-th
        of N+1 each), coarse first: every ``MOTION_COARSE_STRIDE``-th sample and the ends, then
        the rest only for segments none of whose coarse samples failed. A segment that fails is
        decided without its other samples (they read invalid, bound −inf); the rest get exactly
        the values one batch would give (a state's values do not depend on its batch). The
        spared samples still count in ``states_checked``, the planners' budget unit, so budgets,
        and with them every planner result, are those of evaluating every sample."""
        coarse = (k % MOTION_COARSE_STRIDE == 0) | (k == N)
        if coarse.all():
            ok, _, d = self.evaluate_bounds(X)
            return ok, d
        ok = np.zeros(len(X), dtype=bool)
        d = np.full(len(X), -np.inf)
        first = np.flatnonzero(coarse)
        ok[first], _, d[first] = self.evaluate_bounds(X[first])
        dead = np.zeros(int(seg.max()) + 1, dtype=bool)
        dead[seg[first[~ok[first]]]] = True
        rest = np.flatnonzero(~coarse & ~dead[seg])
        if len(rest):
            ok[rest], _, d[rest] = self.evaluate_bounds(X[rest])
        self.states_checked += len(X) - len(first) - len(rest)  # the spared samples (see above)
        return ok, d

    def _motions_valid_block(self, XA: np.ndarray, XB: np.ndarray, travel: np.ndarray) -> np.ndarray:
        """The motion test of every segment of one block (``travel``: :meth:`_travel`). The
        segment is sampled with sphere travel ≤ ``motion_step_m`` between samples (all must be
        valid); sub-intervals that fail the Lipschitz sum test (module doc) are bisected until
        the travel ≤ ``motion_min_step_m``, where the plain sample check is accepted. The
        samples of all segments are evaluated in one pass, then the midpoints of all segments
        in one pass per round, so a segment's states, bounds and decisions do not depend on
        the others in its block."""
        B = XA.shape[0]
        finite = np.all(np.isfinite(XA), axis=1) & np.all(np.isfinite(XB), axis=1)
        D = np.where(finite[:, None], XB - XA, 0.0)
        N = np.maximum(1, np.ceil(travel / self.model.motion_step_m).astype(np.int64))
        counts = N + 1
        seg = np.repeat(np.arange(B), counts)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        k = np.arange(counts.sum()) - np.repeat(starts, counts)
        Nr = np.repeat(N, counts)
        tt = np.where(k == Nr, 1.0, k * (1.0 / Nr))  # the values of np.linspace(0, 1, N + 1)
        ok, d = self._samples_valid(np.where(finite[seg, None], XA[seg] + tt[:, None] * D[seg], 0.0), seg, k, Nr)
        out = np.logical_and.reduceat(ok, starts) & finite
        d = d - self.margin_m  # certify d_O > δ between samples, as at them
        delta = travel / N
        pair = (seg[:-1] == seg[1:]) & out[seg[:-1]]  # consecutive samples of one segment still valid
        bad = np.flatnonzero(pair & (d[:-1] + d[1:] <= delta[seg[:-1]]))
        s, ta, tb, da, db = seg[bad], tt[bad], tt[bad + 1], d[bad], d[bad + 1]
        finest = self.model.motion_min_step_m * (1 + 1e-9)
        while len(s):
            live = delta[s] > finest  # at the finest resolution the discrete check has passed
            s, ta, tb, da, db = s[live], ta[live], tb[live], da[live], db[live]
            if not len(s):
                break
            tm = 0.5 * (ta + tb)
            okm, _, dm = self.evaluate_bounds(XA[s] + tm[:, None] * D[s])
            out[s[~okm]] = False
            alive = out[s]
            s, ta, tb, tm, da, db, dm = s[alive], ta[alive], tb[alive], tm[alive], da[alive], db[alive], dm[alive]
            dm = dm - self.margin_m
            delta[np.unique(s)] *= 0.5
            s, ta, tb = np.concatenate([s, s]), np.concatenate([ta, tm]), np.concatenate([tm, tb])
            da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
            keep = da + db <= delta[s]
            s, ta, tb, da, db = s[keep], ta[keep], tb[keep], da[keep], db[keep]
        return out
