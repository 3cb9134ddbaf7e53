"""f_SDF stored in blocks near the obstacles (a narrow band, #23): the stored nodes are the dense
grid's, every other block holds a certified bound, and the checker decides as with the dense grid."""
from __future__ import annotations

import numpy as np
import pytest
from collision_scenes import GRID_PARAMS, ball_robot

from propcover.core.errors import ConfigError
from propcover.core.testing import run_stage
from propcover.plugins.collision.checker import CollisionChecker
from propcover.plugins.collision.geometry import BlockSDF, ExactSDF, GridSDF
from propcover.plugins.collision.model import layered_sdf, lookup_for
from propcover.plugins.collision.sdf_grid import SdfGridCollision
from propcover.plugins.scene.artifacts import SurfaceSet

BLOCKS = {**GRID_PARAMS, "storage": "blocks", "block_cells": 4, "narrow_band_m": 0.1}


@pytest.fixture(scope="module")
def block_model(scene):
    return run_stage(SdfGridCollision, BLOCKS, {"obstacles": scene, "surfaces": SurfaceSet.empty(),
                                                "robot": ball_robot()})["collision"]


def test_blocks_hold_the_dense_grids_nodes_and_skip_the_far_water(block_model, grid_model):
    m = block_model
    assert m.grid.size == 0 and m.block_cells == 4
    stored = int((m.grid_block_index >= 0).sum())
    assert 0 < stored < m.grid_block_index.size  # some blocks are far from every surface
    # each stored node is the dense grid's node at the same position (same origin and spacing)
    dense = grid_model.grid
    b = m.block_cells
    for I, J, K in np.argwhere(m.grid_block_index >= 0)[:40]:
        block = m.grid_blocks[m.grid_block_index[I, J, K]]
        part = dense[I * b:I * b + b + 1, J * b:J * b + b + 1, K * b:K * b + b + 1]
        assert np.array_equal(block[:part.shape[0], :part.shape[1], :part.shape[2]], part)
    assert m.grid_shape()[0] >= dense.shape[0] and np.allclose(m.grid_origin, grid_model.grid_origin)


def test_stored_blocks_interpolate_as_the_dense_grid_and_the_rest_is_a_bound(block_model, grid_model, scene):
    rng = np.random.default_rng(7)
    lo, hi = grid_model.grid_box()
    allv = np.concatenate(scene.vertices)
    pts = np.concatenate([rng.uniform(lo, hi, size=(6000, 3)),
                          allv[rng.integers(0, len(allv), 4000)] + rng.uniform(-0.08, 0.08, size=(4000, 3))])
    pts = np.clip(pts, lo, hi)
    f = block_model.coarse_sdf()
    assert isinstance(f, BlockSDF)
    val, known = f.lookup(pts)
    dense = GridSDF(grid_model.grid_origin, grid_model.spacing_m, grid_model.grid)(pts)
    assert known.sum() > 3000 and (~known).sum() > 1000
    assert np.allclose(val[known], dense[known], atol=2e-6)
    exact = ExactSDF(scene.vertices, scene.faces, block_model.watertight, scene.no_go)(pts)
    far = ~known
    out, ins = far & (exact >= 0), far & (exact < 0)
    assert np.all(val[out] <= exact[out] + 1e-6) and np.all(val[out] >= BLOCKS["narrow_band_m"] - 1e-6)
    assert np.all(val[ins] >= exact[ins] - 1e-6) and np.all(val[ins] <= -BLOCKS["narrow_band_m"] + 1e-6)
    # outside the box: a lower bound, as the dense grid's
    outside = hi + np.array([[0.3, 0.0, 0.0]])
    assert float(f(outside)[0]) <= float(ExactSDF(scene.vertices, scene.faces, block_model.watertight,
                                                  scene.no_go)(outside)[0]) + 1e-6
    assert block_model.grid_error_m <= grid_model.spacing_m


def test_the_checker_decides_as_with_the_dense_grid(block_model, grid_model):
    robot = ball_robot()
    rng = np.random.default_rng(8)
    XI = np.zeros((3000, 6))
    XI[:, :3] = rng.uniform(-0.9, 0.9, size=(3000, 3))
    dense, blocks = CollisionChecker(grid_model, robot), CollisionChecker(block_model, robot)
    v_d, v_b = dense.valid(XI), blocks.valid(XI)
    assert v_d.any() and (~v_d).any()
    assert np.array_equal(v_d, v_b)
    # both are within the grid's error bound of the exact d_O (python-fcl) from above (grid values
    # kept above the exact band)
    d_d, d_b = dense.d_O(XI), blocks.d_O(XI)
    exact = dense.min_distance(XI)
    e = dense.grid_error_bound_m + 1e-5
    assert np.all(d_b <= exact + e) and np.all(d_d <= exact + e)
    # near the obstacles the two agree (the same nodes, or both exact), but for spheres at the edge
    # of the exact band, which one answers exactly and the other from its grid
    near = exact < 0.03
    assert near.sum() > 50 and np.mean(np.abs(d_b[near] - d_d[near]) <= 1e-5) > 0.95


def test_auto_keeps_a_grid_that_fits_dense_and_blocks_one_that_does_not(scene):
    inputs = {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()}
    fits = run_stage(SdfGridCollision, {**GRID_PARAMS, "storage": "auto"}, inputs)["collision"]
    assert fits.grid.size and not fits.block_cells
    wide = {**GRID_PARAMS, "padding_m": 1.0, "narrow_band_m": 0.05}
    dense = run_stage(SdfGridCollision, {**wide, "storage": "dense", "validation_points": 10}, inputs)["collision"]
    cap = dense.grid.size - 1  # one node too many for a dense grid
    big = run_stage(SdfGridCollision, {**wide, "storage": "auto", "max_nodes": cap}, inputs)["collision"]
    assert big.grid.size == 0 and big.block_cells == 8
    stored = int((big.grid_block_index >= 0).sum()) * 9 ** 3
    assert stored <= cap and stored < 0.5 * dense.grid.size
    with pytest.raises(ConfigError, match="narrow the band"):
        run_stage(SdfGridCollision, {**GRID_PARAMS, "storage": "blocks", "max_nodes": 1000}, inputs)


def test_a_fine_grid_in_blocks_answers_near_the_surface_and_defers_elsewhere(scene):
    from collision_scenes import box_scene

    obstacles = box_scene()
    surf = SurfaceSet(names=["rudder_face"], vertices=[obstacles.vertices[0]], faces=[obstacles.faces[0]],
                      root_vertices=[np.zeros(0, np.int64)])
    params = {**GRID_PARAMS, "fine_spacing_m": 0.005, "fine_padding_m": 0.05}
    inputs = {"obstacles": obstacles, "surfaces": surf, "robot": ball_robot()}
    dense = run_stage(SdfGridCollision, params, inputs)["collision"]
    blocks = run_stage(SdfGridCollision, {**params, "storage": "blocks", "fine_band_m": 0.02}, inputs)["collision"]
    assert blocks.fine_grid.size == 0 and blocks.fine_block_index.size and blocks.has_fine
    lo, hi = dense.grid_box(fine=True)
    rng = np.random.default_rng(9)
    pts = rng.uniform(lo, hi, size=(5000, 3))
    vd, ed = layered_sdf(dense)(pts)
    vb, eb = layered_sdf(blocks)(pts)
    fine_known = blocks.fine_sdf().lookup(pts)[1]
    assert fine_known.any() and (~fine_known).any()
    assert np.allclose(vb[fine_known], vd[fine_known], atol=2e-6) and np.array_equal(eb[fine_known], ed[fine_known])
    assert np.all(eb[~fine_known] == layered_sdf(blocks).coarse_error_m)
    assert callable(lookup_for(blocks))
