"""A tiny exact scene for the connector tests: the UVMS cleaning two patches of a cylinder.

The surface is the outside of a vertical cylinder (axis through ``c``) that sits right in
front of the UVMS's home tool pose. IK solutions are exact by construction: turning the
whole robot about the cylinder axis by θ and lifting it by h maps the home contact to the
point at (θ, h) with the right normal, and changing the wrist roll q4 spins the tool
about its own axis (same tool pose): family k uses q4 = home + ``roll_offsets[k]``.
Two patches separated by an angular gap form two components (a lift-off is needed).
A solid cylinder slightly inside the surface is the obstacle.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from propcover.core.testing import run_stage
from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.ik.artifacts import REASONS, IKFamilies
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet

RADIUS = 0.3


@dataclass
class Scene:
    robot: object
    model: object
    samples: Samples
    adjacency: Adjacency
    ik: IKFamilies
    clusters: Clusters
    surfaces: SurfaceSet


def cylinder_surface(center: np.ndarray, height: float = 0.4, sections: int = 512) -> SurfaceSet:
    """The cleaned surface as a mesh: an open tube of radius RADIUS about the vertical axis
    through ``center`` (sagitta < 0.01 mm)."""
    tube = trimesh.creation.cylinder(radius=RADIUS, height=height, sections=sections)
    tube.apply_translation(center)
    keep = np.abs(tube.face_normals[:, 2]) < 0.5  # drop the caps
    tube = trimesh.Trimesh(tube.vertices, tube.faces[keep], process=True)
    ring = np.flatnonzero(np.abs(tube.vertices[:, 2] - (center[2] - height / 2)) < 1e-9)
    return SurfaceSet(names=["tube"], vertices=[np.asarray(tube.vertices, float)],
                      faces=[np.asarray(tube.faces, np.int64)], root_vertices=[ring.astype(np.int64)])


def _rotz(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


_ROBOT = None


def uvms():
    global _ROBOT
    if _ROBOT is None:
        from propcover.plugins.robot.uvms import UVMSRobot
        from propcover.plugins.scene.artifacts import SurfaceSet

        _ROBOT = run_stage(UVMSRobot, {}, {"surfaces": SurfaceSet.empty()})["robot"]
    return _ROBOT


def cylinder_scene(patches: tuple[tuple[float, float], ...] = ((-0.5, -0.05), (0.15, 0.5)),
                   heights: tuple[float, float] = (-0.05, 0.05), spacing: float = 0.05, block: int = 2,
                   roll_offsets: tuple[float, ...] = (0.0, 1.3), obstacle: bool = True,
                   grid_m: float = 0.03) -> Scene:
    """Patches = (θ_min, θ_max) [rad] on the cylinder; clusters = block × block grid cells."""
    from propcover.plugins.collision.sdf_grid import SdfGridCollision
    from propcover.plugins.robot.kinematics import Kinematics

    robot = uvms()
    kin = Kinematics(robot)
    home = np.asarray(robot.home, float)
    p0, n0 = kin.tool_pose(home)
    c = p0 + RADIUS * n0  # the axis is R ahead of the tool, along its x-axis
    P, Nrm, PHI, SID, ISO, XI0 = [], [], [], [], [], []
    edges, labels, exemplars, kappa = [], [], [], []
    dth = spacing / RADIUS
    base = 0
    n_cl = 0
    for sid, (t0, t1) in enumerate(patches):
        th = np.arange(t0, t1 + 1e-9, dth)
        hs = np.arange(heights[0], heights[1] + 1e-9, spacing)
        T, H = np.meshgrid(th, hs, indexing="ij")
        nu, nv = T.shape
        R = _rotz(T.ravel())
        pts = c + np.einsum("bij,j->bi", R, p0 - c) + np.c_[np.zeros(T.size), np.zeros(T.size), H.ravel()]
        nrm = np.einsum("bij,j->bi", R, -n0)
        xi = np.tile(home, (T.size, 1))
        xi[:, :3] = c + np.einsum("bij,j->bi", R, home[:3] - c) + np.c_[np.zeros(T.size), np.zeros(T.size), H.ravel()]
        xi[:, 5] = home[5] + T.ravel()
        P.append(pts)
        Nrm.append(nrm)
        PHI.append(H.ravel() - heights[0])
        SID.append(np.full(T.size, sid))
        ISO.append(np.rint((H.ravel() - heights[0]) / spacing).astype(np.int64))
        XI0.append(xi)
        idx = base + np.arange(T.size).reshape(nu, nv)
        edges += [np.c_[idx[:-1, :].ravel(), idx[1:, :].ravel()], np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()],
                  np.c_[idx[:-1, :-1].ravel(), idx[1:, 1:].ravel()]]
        lab = np.zeros((nu, nv), dtype=np.int64)
        bu, bv = -(-nu // block), -(-nv // block)
        for a in range(bu):
            for b in range(bv):
                lab[a * block:(a + 1) * block, b * block:(b + 1) * block] = n_cl
                exemplars.append(int(idx[a * block, b * block]))
                kappa.append(sid)
                n_cl += 1
        labels.append(lab.ravel())
        base += T.size
    P, Nrm = np.concatenate(P), np.concatenate(Nrm)
    X0 = np.concatenate(XI0)
    labels = np.concatenate(labels)
    E = np.concatenate(edges)
    E = np.unique(np.sort(E, axis=1), axis=0).astype(np.int64)
    samples = Samples(points=P, normals=Nrm, phi=np.concatenate(PHI), surface_id=np.concatenate(SID).astype(np.int64),
                      isoline_id=np.concatenate(ISO), spacing_m=spacing,
                      surface_names=[f"patch{i}" for i in range(len(patches))])
    adjacency = Adjacency(edges=E, isolated=np.zeros(0, np.int64))
    ex = np.array(exemplars, dtype=np.int64)
    ce = labels[E]
    ce = ce[ce[:, 0] != ce[:, 1]]
    ex_edges = np.unique(np.sort(ce, axis=1), axis=0).astype(np.int64).reshape(-1, 2)
    kap = np.array(kappa, dtype=np.int64)
    clusters = Clusters(labels=labels, exemplars=ex, exemplar_edges=ex_edges, kappa=kap,
                        n_components=len(patches))
    # IK families: rows sorted by (cluster, family, point in cluster with the exemplar first)
    rows_xi, rows_pt, rows_cl, rows_fa = [], [], [], []
    for cl in range(n_cl):
        mem = np.flatnonzero(labels == cl)
        mem = np.concatenate([[ex[cl]], mem[mem != ex[cl]]])
        for k, off in enumerate(roll_offsets):
            x = X0[mem].copy()
            x[:, 9] += off
            rows_xi.append(x)
            rows_pt.append(mem)
            rows_cl.append(np.full(len(mem), cl))
            rows_fa.append(np.full(len(mem), k))
    configs = np.concatenate(rows_xi)
    # obstacle: a solid cylinder 2 cm inside the cleaned surface
    if obstacle:
        cyl = trimesh.creation.cylinder(radius=RADIUS - 0.02, height=0.3, sections=64)
        cyl.apply_translation(c)
        obs = ObstacleSet(names=["cylinder"], vertices=[np.asarray(cyl.vertices)],
                          faces=[np.asarray(cyl.faces, np.int64)], no_go=[])
    else:
        box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
        box.apply_translation(c + np.array([0.0, 0.0, -1.0]))
        obs = ObstacleSet(names=["box"], vertices=[np.asarray(box.vertices)], faces=[np.asarray(box.faces, np.int64)],
                          no_go=[])
    model = run_stage(SdfGridCollision, {"spacing_m": grid_m, "padding_m": 1.3, "validation_points": 200},
                      {"obstacles": obs, "surfaces": SurfaceSet.empty(), "robot": robot})["collision"]
    from propcover.plugins.collision.checker import CollisionChecker

    d = CollisionChecker(model, robot, kinematics=kin).d_O(configs)
    tp, tn = kin.tool_pose(configs)
    fields = dict(configs=configs, point=np.concatenate(rows_pt).astype(np.int64),
                    cluster=np.concatenate(rows_cl).astype(np.int64), family=np.concatenate(rows_fa).astype(np.int64),
                    d_O=np.asarray(d, float), labels=labels, exemplars=ex,
                    n_families=np.full(n_cl, len(roll_offsets), dtype=np.int64), source_cluster=np.arange(n_cl),
                    exemplar_edges=ex_edges, kappa=kap, n_components=len(patches), removed=np.zeros(0, np.int64),
                    removed_reason=np.zeros(0, np.int64), reason_names=list(REASONS), tau_p_m=0.005, tau_o=0.2,
                    stats={}, tool_p=tp, tool_n=tn, points=P.copy(), ghost_centers=np.zeros((0, kin.n_spheres, 3)),
                    ghost_cluster=np.zeros(0, np.int64), sphere_radius=np.asarray(robot.sphere_radius, float))
    import dataclasses

    names = {f.name for f in dataclasses.fields(IKFamilies)}
    ik = IKFamilies(**{k: v for k, v in fields.items() if k in names})
    return Scene(robot=robot, model=model, samples=samples, adjacency=adjacency, ik=ik, clusters=clusters,
                 surfaces=cylinder_surface(c))
