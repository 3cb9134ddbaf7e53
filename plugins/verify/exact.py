"""Exact clearance of the exported robot: URDF collision bodies against triangle meshes.

What a user can check with the files a run hands out (``scene/robot.urdf``, ``scene/*.stl``,
``trajectory.csv``), independently of the planner's sphere model and SDF:

* bodies: the URDF's ``<collision>`` geometry, loaded by pinocchio
  (``buildGeomFromUrdfString``, coal shapes: boxes, cylinders, spheres, meshes), placed by
  pinocchio's forward kinematics (free-flyer root for a floating base, ξ's roll-pitch-yaw
  turned into its quaternion);
* meshes: coal ``BVHModelOBBRSS`` of every scene mesh (obstacles and the surfaces being
  cleaned); no-go regions as coal ``Halfspace`` / ``Box`` solids;
* samples: the trajectory's cubic Hermite interpolant of (t_i, ξ_i, ξ̇_i), subdivided so
  that between checked configurations no DOF moves more than ``max_joint_step_rad``
  (rotations) / ``max_step_m`` (translations, prismatic) and the tool frame's origin moves
  at most ``max_step_m`` (:func:`dense_samples`);
* distances: coal's exact distance for every (sample, body, mesh) the broad phase cannot
  rule out. The broad phase is each body's bounding sphere (coal's local AABB centre and
  radius): its centre's exact distance to all meshes (Open3D, one batched query) minus its
  radius is a lower bound; every pair whose bound is below ``band_m`` is measured, so each
  reported minimum below the band is exact (a pair never within it is measured once, at
  its lowest bound, and flagged ``exact: False``).
  coal reports a distance ≤ 0 when the body crosses a mesh's triangles, but a positive one
  for a body wholly inside a closed mesh, so a body whose bounding-sphere centre lies inside
  a watertight mesh (Open3D occupancy) counts as penetrating, at minus that distance.

Self-collision (with ``self_disabled``): every pair of bodies the rule of
``robot/self_collision.py`` names (non-adjacent links, not a disabled pair) is measured the
same way (bounding spheres' gap as the broad phase, coal distance within the band); such a
pair is reported with role "self" and the other body (and link) as its "mesh".

Results: the closest (body, mesh) pair overall, per mesh and per link, with the sample's time.
Nothing here knows the planner: a wrong sphere cover, SDF or kinematics shows up as a
negative distance.
"""
from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.plugins.collision.geometry import box_distance, nogo_signed_distance

BOUND_SLACK_M = 1e-5  # float32 broad phase: keep pairs whose lower bound is within this of the band


@dataclass
class Mesh:
    """A triangle mesh of the scene, with its role ("obstacle" or "surface")."""

    name: str
    vertices: np.ndarray  # (V, 3) float64 [m]
    faces: np.ndarray  # (F, 3) int64
    role: str = "obstacle"
    watertight: bool | None = None  # None: decided here (trimesh)


@dataclass
class PairMin:
    """The smallest exact distance of one (body, mesh) pair over the samples."""

    body: str  # geometry object name (pinocchio: <link>_<k>)
    link: str
    mesh: str
    role: str
    distance_m: float
    time_s: float
    sample: int
    exact: bool = True  # False: never within the band; the distance is then ≥ the band, this is one sample's


@dataclass
class ExactReport:
    """Exact clearance of every collision body to every mesh over the dense samples."""

    samples: int
    max_tool_step_m: float
    max_joint_step: float
    band_m: float
    pairs_measured: int
    pairs: list[PairMin] = field(default_factory=list)  # one per (body, mesh) measured, sorted by distance

    def closest(self, role: str | None = None, links: Sequence[str] | None = None) -> PairMin | None:
        """The closest measured pair (optionally of one mesh role and of some links)."""
        for p in self.pairs:
            if (role is None or p.role == role) and (links is None or p.link in links):
                return p
        return None

    def merged(self, other: "ExactReport") -> "ExactReport":
        """Both reports' samples in one: the smaller minimum of each (body, mesh) pair."""
        best: dict[tuple[str, str], PairMin] = {}
        for q in self.pairs + other.pairs:
            k = (q.body, q.mesh)
            if k not in best or q.distance_m < best[k].distance_m:
                best[k] = q
        return ExactReport(self.samples + other.samples, max(self.max_tool_step_m, other.max_tool_step_m),
                           max(self.max_joint_step, other.max_joint_step), self.band_m,
                           self.pairs_measured + other.pairs_measured,
                           sorted(best.values(), key=lambda q: q.distance_m))

    def to_json(self) -> dict[str, Any]:
        return {"samples": self.samples, "max_tool_step_m": self.max_tool_step_m,
                "max_joint_step": self.max_joint_step, "band_m": self.band_m,
                "pairs_measured": self.pairs_measured,
                "closest": [p.__dict__ for p in self.pairs[:20]]}


@contextlib.contextmanager
def _quiet_stderr():
    """Silence C++ stderr (urdfdom prints parse errors itself) around a call."""
    fd = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(fd, 2)
        os.close(fd)


def rpy_quaternion(rpy: np.ndarray) -> np.ndarray:
    """(K, 4) quaternions (x, y, z, w) of URDF roll-pitch-yaw (K, 3): R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = (np.asarray(rpy, float)[:, k] / 2 for k in range(3))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=1)


class RobotBodies:
    """The URDF's collision bodies under pinocchio FK, for a ξ chart of DOF names."""

    def __init__(self, urdf: str, dof_names: Sequence[str], floating_base: bool, tool_frame: str,
                 package_dirs: Sequence[str] = ()) -> None:
        import pinocchio as pin

        self.pin = pin
        try:
            with _quiet_stderr():
                if floating_base:
                    self.model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
                else:
                    self.model = pin.buildModelFromXML(urdf)
                self.geom = pin.buildGeomFromUrdfString(self.model, urdf, pin.GeometryType.COLLISION,
                                                        package_dirs=list(package_dirs))
        except (RuntimeError, ValueError) as exc:
            raise InputError(f"robot URDF: pinocchio cannot load it: {exc}") from None
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.geom)
        self.floating = bool(floating_base)
        names = list(dof_names)
        off = 6 if self.floating else 0
        if self.floating and names[:6] != ["x", "y", "z", "roll", "pitch", "yaw"]:
            raise InputError(f"a floating base needs ξ to start with x, y, z, roll, pitch, yaw; got {names[:6]}")
        # ξ column → pinocchio q slot (continuous joints take cos, sin)
        self._cols: list[tuple[int, int, int]] = []  # (ξ column, q index, nq)
        for j in range(1, self.model.njoints):
            jname = self.model.names[j]
            if jname == "root_joint" and self.floating:
                continue
            if jname not in names:
                raise InputError(f"URDF joint {jname!r} has no column in ξ {names}")
            self._cols.append((names.index(jname), self.model.idx_qs[j], self.model.nqs[j]))
        if len(self._cols) + off != len(names):
            raise InputError(f"ξ has {len(names)} columns; the URDF has {len(self._cols)} joints "
                             f"(+6 for the floating base: {self.floating})")
        if not self.model.existFrame(tool_frame):
            raise InputError(f"URDF has no frame {tool_frame!r} (the tool frame)")
        self.tool_fid = self.model.getFrameId(tool_frame)
        self.n = len(names)
        self.bodies = []
        for go in self.geom.geometryObjects:
            go.geometry.computeLocalAABB()
            self.bodies.append((go.name, self.model.frames[go.parentFrame].name))
        self.centre_local = np.array([np.asarray(go.geometry.aabb_center, float) for go in self.geom.geometryObjects])
        self.radius = np.array([float(go.geometry.aabb_radius) for go in self.geom.geometryObjects])
        self.shapes = [go.geometry for go in self.geom.geometryObjects]
        if not self.bodies:
            raise InputError("robot URDF has no <collision> geometry to check")

    def step_scale(self, max_step_m: float, max_joint_step_rad: float) -> np.ndarray:
        """(n,) the largest change of each DOF between checked samples: ``max_step_m`` for the
        base translation and prismatic joints, ``max_joint_step_rad`` for rotations."""
        s = np.full(self.n, float(max_joint_step_rad))
        if self.floating:
            s[:3] = max_step_m
        for col, iq, nq in self._cols:
            j = next(j for j in range(1, self.model.njoints) if self.model.idx_qs[j] == iq)
            if self.model.joints[j].shortname().startswith("JointModelP"):
                s[col] = max_step_m
        return s

    def q_of(self, XI: np.ndarray) -> np.ndarray:
        """pinocchio configurations (K, nq) of ξ rows (K, n)."""
        X = np.asarray(XI, float).reshape(-1, self.n)
        Q = np.zeros((len(X), self.model.nq))
        if self.floating:
            Q[:, :3] = X[:, :3]
            Q[:, 3:7] = rpy_quaternion(X[:, 3:6])
        for col, iq, nq in self._cols:
            if nq == 2:
                Q[:, iq], Q[:, iq + 1] = np.cos(X[:, col]), np.sin(X[:, col])
            else:
                Q[:, iq] = X[:, col]
        return Q

    def tool_positions(self, XI: np.ndarray) -> np.ndarray:
        """The tool frame's origin (K, 3) [m] for ξ rows (K, n)."""
        pin = self.pin
        out = np.empty((len(XI), 3))
        for k, q in enumerate(self.q_of(XI)):
            pin.framesForwardKinematics(self.model, self.data, q)
            out[k] = self.data.oMf[self.tool_fid].translation
        return out

    def placements(self, XI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (K, G, 3, 3) and translations (K, G, 3) of every body."""
        pin = self.pin
        Q = self.q_of(XI)
        G = len(self.bodies)
        Rs, ts = np.empty((len(Q), G, 3, 3)), np.empty((len(Q), G, 3))
        for k, q in enumerate(Q):
            pin.forwardKinematics(self.model, self.data, q)
            pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)
            for g in range(G):
                M = self.gdata.oMg[g]
                Rs[k, g], ts[k, g] = M.rotation, M.translation
        return Rs, ts


def dense_samples(t: np.ndarray, X: np.ndarray, V: np.ndarray, step_scale: np.ndarray, tool_fk: Any,
                  max_step_m: float, max_rounds: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """(times (K,), ξ (K, n)) of the Hermite interpolant of knots (t, ξ, ξ̇) with every DOF
    step ≤ ``step_scale`` and every tool step ≤ ``max_step_m`` between consecutive samples
    (knots included).

    The DOF rule is exact: in a k-th of an interval DOF j moves at most max|dξ_j/ds|/k
    (:func:`hermite_max_step`). The tool rule is enforced on the chords of the tool frame's
    origin: intervals whose sampled tool steps exceed it are split further.
    """
    from propcover.plugins.verify.checks import hermite_arrays, hermite_max_step

    t, X, V = np.asarray(t, float), np.asarray(X, float), np.asarray(V, float)
    E = len(t) - 1
    if E <= 0:
        return t.copy(), X.copy()
    h = np.diff(t)
    per = np.maximum(1, np.ceil((hermite_max_step(t, X, V) / step_scale[None, :]).max(axis=1) - 1e-9)).astype(np.int64)
    for _ in range(max_rounds):
        interval = np.repeat(np.arange(E), per)
        start = np.concatenate([[0], np.cumsum(per)[:-1]])
        frac = (np.arange(len(interval)) - np.repeat(start, per)) / np.repeat(per, per)
        interval = np.append(interval, E - 1)
        frac = np.append(frac, 1.0)
        XS = hermite_arrays(t, X, V, interval, frac)[0]
        step = np.linalg.norm(np.diff(tool_fk(XS), axis=0), axis=1)
        worst = np.zeros(E)
        np.maximum.at(worst, interval[:-1], step)
        bad = worst > max_step_m
        if not bad.any():
            break
        per[bad] = np.ceil(per[bad] * np.maximum(worst[bad] / max_step_m, 1.5)).astype(np.int64)
    else:
        raise InputError(f"exact check: could not resample the trajectory to tool steps ≤ {max_step_m} m "
                         f"in {max_rounds} rounds (a jump in the trajectory?)")
    return t[interval] + frac * h[interval], XS


def _coal_mesh(V: np.ndarray, F: np.ndarray) -> Any:
    import coal

    b = coal.BVHModelOBBRSS()
    b.beginModel(len(F), len(V))
    b.addVertices(np.ascontiguousarray(V, dtype=np.float64))
    b.addTriangles(np.ascontiguousarray(F, dtype=np.int64))
    b.endModel()
    return b


def _no_go_solid(region: dict) -> tuple[Any, Any]:
    """(coal shape, its world transform) of a no-go region (forbidden where normal·p > offset / the box)."""
    import coal

    if region["type"] == "halfspace":
        n = np.asarray(region["normal"], float)
        k = float(np.linalg.norm(n))
        return coal.Halfspace(-n / k, -float(region["offset"]) / k), coal.Transform3s()
    lo, hi = np.asarray(region["min"], float), np.asarray(region["max"], float)
    T = coal.Transform3s()
    T.setTranslation((lo + hi) / 2)
    return coal.Box(*(hi - lo)), T


class ExactChecker:
    """Exact distances of a robot's URDF bodies to scene meshes and no-go regions (module doc)."""

    def __init__(self, bodies: RobotBodies, meshes: Sequence[Mesh], no_go: Sequence[dict] = (),
                 self_disabled: Sequence[Sequence[str]] | None = None) -> None:
        """``self_disabled``: link pairs that may touch (``RobotSpec.self_disabled``); with it (a
        list, maybe empty) the bodies are also checked against each other by the rule of
        ``robot/self_collision.py`` (role "self"); None checks no self-collision."""
        import open3d as o3d

        from propcover.plugins.robot.self_collision import geometry_pairs

        from propcover.plugins.collision.geometry import MeshSDF, is_watertight

        self.bodies = bodies
        self.meshes = list(meshes)
        if not self.meshes:
            raise InputError("exact check: no scene meshes to check the robot against")
        closed = [m.watertight if m.watertight is not None else is_watertight(m.vertices, m.faces) for m in self.meshes]
        self.closed = closed
        self.coal_meshes = [_coal_mesh(m.vertices, m.faces) for m in self.meshes]
        self.aabb = np.array([(np.asarray(m.vertices).min(axis=0), np.asarray(m.vertices).max(axis=0))
                              for m in self.meshes])  # (M, 2, 3): each mesh's (min, max) corners
        self._all = MeshSDF([m.vertices for m in self.meshes], [m.faces for m in self.meshes], [False] * len(closed))
        self._inside = [MeshSDF([m.vertices], [m.faces], [True]) if c else None for m, c in zip(self.meshes, closed)]
        self.no_go = [dict(r) for r in no_go]
        self._no_go = [_no_go_solid(r) for r in self.no_go]
        self._o3d = o3d
        #: (body, body) index pairs checked for self-collision
        self.self_pairs = [] if self_disabled is None else geometry_pairs(bodies.model, bodies.geom, self_disabled)

    def _target(self, target: int) -> tuple[Any, Any]:
        """(coal shape, placement) of mesh / no-go region ``target`` (meshes in the world frame)."""
        import coal

        if target < len(self.meshes):
            return self.coal_meshes[target], coal.Transform3s()
        return self._no_go[target - len(self.meshes)]

    def _pair_distance(self, a: Any, Ta: Any, b: Any, Tb: Any) -> float:
        """Exact distance between two placed coal shapes."""
        import coal

        return float(coal.distance(a, Ta, b, Tb, self._req, coal.DistanceResult()))

    @staticmethod
    def _pair_closer_than(a: Any, Ta: Any, b: Any, Tb: Any, margin_m: float) -> bool:
        """True if two placed coal shapes may be closer than ``margin_m`` (≥ 0): coal's collision
        test with that security margin, much cheaper than a distance when they are far apart."""
        import coal

        req = coal.CollisionRequest()
        req.security_margin = float(margin_m)
        return bool(coal.collide(a, Ta, b, Tb, req, coal.CollisionResult()))

    def _distance(self, g: int, target: int, R: np.ndarray, t: np.ndarray, inside: bool = False) -> float:
        """Exact distance of body ``g`` placed at (R, t) to mesh / no-go region ``target``."""
        import coal

        d = self._pair_distance(self.bodies.shapes[g], coal.Transform3s(R, t), *self._target(target))
        return -d if inside and d > 0 and target < len(self.meshes) else d  # wholly inside a closed mesh

    def _closer_than(self, g: int, target: int, R: np.ndarray, t: np.ndarray, margin_m: float) -> bool:
        """True if body ``g`` at (R, t) may be closer than ``margin_m`` (≥ 0) to ``target``."""
        import coal

        return self._pair_closer_than(self.bodies.shapes[g], coal.Transform3s(R, t), *self._target(target), margin_m)

    def _self_chunk(self, a: int, Rs: np.ndarray, ts: np.ndarray, cw: np.ndarray, band_m: float,
                    best: dict, bounds: list) -> int:
        """Self-collision pairs on one chunk of samples, as :meth:`check` does for meshes: the
        bounding spheres' gap is the broad phase, pairs within the band are measured."""
        if not self.self_pairs:
            return 0
        P = np.array(self.self_pairs, dtype=np.int64)
        R = self.bodies.radius
        lb = np.linalg.norm(cw[:, P[:, 0]] - cw[:, P[:, 1]], axis=-1) - (R[P[:, 0]] + R[P[:, 1]])  # (K, P)
        near = lb < band_m + BOUND_SLACK_M
        measured = 0
        import coal

        shapes = self.bodies.shapes
        ks, ps = np.nonzero(near)
        for i in np.argsort(lb[ks, ps], kind="stable"):
            k, q = int(ks[i]), int(ps[i])
            g, h = int(P[q, 0]), int(P[q, 1])
            pair = (shapes[g], coal.Transform3s(Rs[k, g], ts[k, g]), shapes[h], coal.Transform3s(Rs[k, h], ts[k, h]))
            d_b = best.get(q, (None,))[0]
            if d_b is not None and not self._pair_closer_than(*pair, max(d_b, 0.0)):
                continue
            d = self._pair_distance(*pair)
            if q not in best or d < best[q][0]:
                best[q] = (d, a + k)
            measured += 1
        bounds.append(np.where(near, np.inf, lb - BOUND_SLACK_M).astype(np.float32))
        return measured

    def check(self, TS: np.ndarray, XS: np.ndarray, band_m: float = 0.05, chunk: int = 4096) -> ExactReport:
        """Exact (body, mesh) minima over the samples (times TS (K,), ξ XS (K, n)).

        Every sample whose lower bound is below ``band_m`` (or whose bounding-sphere centre is
        inside a closed mesh) is measured, so a pair's minimum is exact whenever it is below
        the band: exactly by distance, or, once the pair has a minimum so far, first by coal's
        cheaper collision test with that minimum as security margin (a sample that is not
        closer cannot lower it). A pair never within it is measured once, at its lowest bound (``exact``
        False: its true minimum is ≥ the band).
        """
        import coal

        self._req = coal.DistanceRequest()
        G = len(self.bodies.bodies)
        M = len(self.meshes)
        targets = M + len(self._no_go)
        best: dict[tuple[int, int], tuple[float, int]] = {}
        bounds: list[list[np.ndarray]] = [[] for _ in range(targets)]  # unmeasured lower bounds (K, G) per chunk
        measured = 0

        def keep(g: int, target: int, d: float, k: int) -> None:
            if (g, target) not in best or d < best[(g, target)][0]:
                best[(g, target)] = (d, k)

        R_b = self.bodies.radius[None, :]
        best_self: dict[int, tuple[float, int]] = {}
        bounds_self: list[np.ndarray] = []
        for a in range(0, len(XS), chunk):
            Rs, ts = self.bodies.placements(XS[a:a + chunk])
            K = len(ts)
            cw = np.einsum("kgij,gj->kgi", Rs, self.bodies.centre_local) + ts  # bounding-sphere centres
            measured += self._self_chunk(a, Rs, ts, cw, band_m, best_self, bounds_self)
            flat = cw.reshape(-1, 3)
            lb_all = self._all.unsigned(flat).reshape(K, G) - R_b
            for target in range(targets):
                inside = np.zeros((K, G), dtype=bool)
                if target < M:
                    box = box_distance(flat, self.aabb[target:target + 1]).reshape(K, G)
                    lb = np.maximum(lb_all, box - R_b)
                    if self._inside[target] is not None:
                        inbox = np.flatnonzero((box == 0).ravel())
                        if len(inbox):
                            inside.ravel()[inbox[self._inside[target].inside(flat[inbox])]] = True
                else:  # the centre's analytic distance to the region
                    lb = nogo_signed_distance(flat, [self.no_go[target - M]]).reshape(K, G) - R_b
                near = (lb < band_m + BOUND_SLACK_M) | inside
                ks, gs = np.nonzero(near)
                for i in np.argsort(lb[ks, gs], kind="stable"):  # likely closest first: a small bound early
                    k, g = int(ks[i]), int(gs[i])
                    d_b = best.get((g, target), (None,))[0]
                    if d_b is not None and not inside[k, g] and \
                            not self._closer_than(g, target, Rs[k, g], ts[k, g], max(d_b, 0.0)):
                        continue  # at least as far as the pair's minimum so far: cannot lower it
                    keep(g, target, self._distance(g, target, Rs[k, g], ts[k, g], bool(inside[k, g])), a + k)
                    measured += 1
                bounds[target].append(np.where(near, np.inf, lb - BOUND_SLACK_M).astype(np.float32))
        # pass 2: a pair never within the band gets one measurement, at its lowest bound
        far: set[tuple[int, int]] = set()
        for target in range(targets):
            lb = np.concatenate(bounds[target]) if bounds[target] else np.zeros((0, G), np.float32)
            for g in range(G):
                if (g, target) in best or not len(lb):
                    continue
                k = int(np.argmin(lb[:, g]))
                Rk, tk = self.bodies.placements(XS[k:k + 1])
                keep(g, target, self._distance(g, target, Rk[0, g], tk[0, g]), k)
                far.add((g, target))
                measured += 1
        far_self: set[int] = set()
        lbs = np.concatenate(bounds_self) if bounds_self else np.zeros((0, 0), np.float32)
        for q in range(len(self.self_pairs)):
            if q in best_self or not len(lbs):
                continue
            k = int(np.argmin(lbs[:, q]))
            g, h = self.self_pairs[q]
            Rk, tk = self.bodies.placements(XS[k:k + 1])
            best_self[q] = (self._pair_distance(self.bodies.shapes[g], coal.Transform3s(Rk[0, g], tk[0, g]),
                                                self.bodies.shapes[h], coal.Transform3s(Rk[0, h], tk[0, h])), k)
            far_self.add(q)
            measured += 1
        pairs = []
        for q, (d, k) in best_self.items():
            g, h = self.self_pairs[q]
            (body, link), (other, other_link) = self.bodies.bodies[g], self.bodies.bodies[h]
            pairs.append(PairMin(body, link, f"{other} ({other_link})", "self", d, float(TS[k]), k, q not in far_self))
        for (g, target), (d, k) in best.items():
            if target < M:
                mname, role = self.meshes[target].name, self.meshes[target].role
            else:
                r = self.no_go[target - M]
                mname, role = f"no_go:{r.get('name', target - M)}", "no_go"
            body, link = self.bodies.bodies[g]
            pairs.append(PairMin(body, link, mname, role, d, float(TS[k]), k, (g, target) not in far))
        pairs.sort(key=lambda q: q.distance_m)
        return ExactReport(len(XS), math.nan, math.nan, float(band_m), measured, pairs)


def check_trajectory(checker: ExactChecker, t: np.ndarray, X: np.ndarray, V: np.ndarray,
                     max_step_m: float = 0.002, max_joint_step_rad: float = 0.005,
                     band_m: float = 0.05) -> ExactReport:
    """Dense samples of the Hermite interpolant of (t, ξ, ξ̇), then their exact (body, mesh) minima."""
    bodies = checker.bodies
    TS, XS = dense_samples(t, X, V, bodies.step_scale(max_step_m, max_joint_step_rad), bodies.tool_positions,
                           max_step_m)
    rep = checker.check(TS, XS, band_m)
    rep.max_tool_step_m = float(max_step_m)
    rep.max_joint_step = float(max_joint_step_rad)
    return rep
