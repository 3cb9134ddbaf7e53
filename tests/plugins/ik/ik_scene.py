"""A small hand-made IK scene: a plate in front of the UVMS, a pillar obstacle, a no-go halfspace.

* 24 points on the plate's front face (x = 1.0, normal −x), 6 × 4 at 5 cm, two clusters
  (left / right half): reachable, except those behind or next to a block standing in
  front of the plate's upper right part (collision);
* 3 points on the plate's back face (x = 1.02, normal +x): the robot would have to sit
  in the no-go halfspace x > 1.08 to clean them;
* 1 point far outside the vehicle workspace (no IK at all).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import trimesh

from propcover.plugins.clusterer.artifacts import Clusters
from propcover.plugins.collision.model import make_model
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.plugins.robot.uvms import UVMSParams, build_uvms_spec
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.scene.artifacts import ObstacleSet

PLATE_X = 1.0


def ik_scene(pillar: bool = True):
    """(inputs dict for an ik stage, info dict)."""
    plate = trimesh.creation.box(extents=(0.02, 0.8, 0.6))
    plate.apply_translation([PLATE_X + 0.01, 0.0, 0.0])
    meshes = [plate]
    names = ["plate"]
    if pillar:  # a block just in front of the plate hiding its upper right part (y ≥ 0, z ≥ 0.07)
        p = trimesh.creation.box(extents=(0.09, 0.2, 0.13))
        p.apply_translation([PLATE_X - 0.055, 0.1, 0.135])
        meshes.append(p)
        names.append("pillar")
    no_go = [{"name": "behind", "type": "halfspace", "normal": [1.0, 0.0, 0.0], "offset": PLATE_X + 0.08}]
    obstacles = ObstacleSet(names=names, vertices=[np.asarray(m.vertices, float) for m in meshes],
                            faces=[np.asarray(m.faces, np.int64) for m in meshes], no_go=no_go)
    gp = SimpleNamespace(occupancy_rays=3, bounds_min=[-1.5, -1.5, -1.2], bounds_max=[1.6, 1.5, 1.2], padding_m=0.0,
                         spacing_m=0.04, max_nodes=10_000_000, validation_points=200, seed=0,
                         motion_step_m=0.02, motion_min_step_m=0.0025, planning_margin_m=0.002, storage="dense")
    collision = make_model(obstacles, "sdf_grid", gp)
    ys, zs = np.arange(6) * 0.05 - 0.125, np.arange(4) * 0.05 + 0.0
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    front = np.c_[np.full(Y.size, PLATE_X), Y.ravel(), Z.ravel()]
    back = np.array([[PLATE_X + 0.02, -0.05, 0.0], [PLATE_X + 0.02, 0.0, 0.0], [PLATE_X + 0.02, 0.05, 0.0]])
    far = np.array([[4.0, 4.0, 4.0]])
    pts = np.vstack([front, back, far])
    nrm = np.vstack([np.tile([-1.0, 0, 0], (len(front), 1)), np.tile([1.0, 0, 0], (3, 1)), [[-1.0, 0, 0]]])
    N = len(pts)
    samples = Samples(points=pts, normals=nrm, phi=np.zeros(N), surface_id=np.zeros(N, np.int64),
                      isoline_id=np.full(N, -1, np.int64), spacing_m=0.05, surface_names=["plate"])
    # 4-neighbour grid edges on the front; back points chained; the far point alone
    idx = np.arange(len(front)).reshape(6, 4)
    e = [(idx[i, j], idx[i + 1, j]) for i in range(5) for j in range(4)]
    e += [(idx[i, j], idx[i, j + 1]) for i in range(6) for j in range(3)]
    b0 = len(front)
    e += [(b0, b0 + 1), (b0 + 1, b0 + 2)]
    edges = np.array(sorted(e), np.int64)
    adjacency = Adjacency(edges=edges, isolated=np.array([N - 1], np.int64))
    labels = np.zeros(N, np.int64)
    labels[idx[3:].ravel()] = 1
    labels[b0:b0 + 3] = 2
    labels[N - 1] = 3
    exemplars = np.array([idx[1, 1], idx[4, 2], b0 + 1, N - 1], np.int64)
    clusters = Clusters(labels=labels, exemplars=exemplars, exemplar_edges=np.array([[0, 1]], np.int64),
                        kappa=np.array([0, 0, 1, 2], np.int64), n_components=3, points=pts)
    robot = build_uvms_spec(UVMSParams())
    inputs = {"samples": samples, "adjacency": adjacency, "clusters": clusters, "robot": robot,
              "collision": collision}
    return inputs, {"front": np.arange(len(front)), "back": np.arange(b0, b0 + 3), "far": N - 1}
