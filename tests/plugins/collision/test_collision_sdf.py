"""f_SDF on the grid against exact distances; signs; no-go regions; the two plugins' contracts."""
from __future__ import annotations

import numpy as np
import pytest
from collision_scenes import GRID_PARAMS, NOGO_BOX, RUDDER_CENTER, RUDDER_EXTENTS, ball_robot, box_scene

from propcover.plugins.scene.artifacts import SurfaceSet  # noqa: E402
from propcover.core.errors import ConfigError, InputError
from propcover.plugins.collision.fcl_exact import FclCollision
from propcover.plugins.collision.sdf_grid import SdfGridCollision
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.collision.geometry import ExactSDF, GridSDF, nogo_signed_distance
from propcover.plugins.collision.model import lookup_for


def test_grid_matches_exact_fcl_within_resolution(grid_model, scene):
    """10,000 random points (half near the obstacles): |grid − exact fcl| ≤ h."""
    rng = np.random.default_rng(1)
    lo, hi = grid_model.grid_box()
    uni = rng.uniform(lo, hi, size=(5000, 3))
    allv = np.concatenate(scene.vertices)
    near = allv[rng.integers(0, len(allv), 5000)] + rng.uniform(-0.05, 0.05, size=(5000, 3))
    pts = np.concatenate([uni, near])
    grid = GridSDF(grid_model.grid_origin, grid_model.spacing_m, grid_model.grid)(pts)
    exact = ExactSDF(scene.vertices, scene.faces, grid_model.watertight, scene.no_go)(pts)
    err = np.abs(grid - exact)
    assert err.max() <= grid_model.spacing_m, f"max error {err.max():.4f} m > h = {grid_model.spacing_m}"
    assert np.median(err) < 0.1 * grid_model.spacing_m
    assert grid_model.grid_error_m <= grid_model.spacing_m
    assert grid.dtype == np.float32 and grid_model.grid.dtype == np.float32


def test_sign_inside_and_outside_the_rudder(grid_model, fcl_model):
    rng = np.random.default_rng(2)
    inside = RUDDER_CENTER + rng.uniform(-0.45, 0.45, size=(500, 3)) * RUDDER_EXTENTS
    for model in (grid_model, fcl_model):
        f = lookup_for(model)
        assert np.all(f(inside) < 0), model.method
        # the rudder centre lies half a thickness deep (exact: 1e-6; grid: the medial ridge
        # is cut by trilinear interpolation, at most h/2 here)
        tol = 1e-6 if model.method == "fcl" else 0.5 * GRID_PARAMS["spacing_m"] + 1e-6
        assert abs(float(f(RUDDER_CENTER[None])[0]) + RUDDER_EXTENTS[0] / 2) <= tol
        # points 0.1 m in front of the rudder face are 0.1 m away
        face = RUDDER_CENTER + np.array([-RUDDER_EXTENTS[0] / 2 - 0.1, 0.0, 0.0])
        pts = face + np.c_[np.zeros(50), rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.3, 0.3, 50)]
        assert np.allclose(f(pts), 0.1, atol=0.005), model.method


def test_no_go_regions_are_solid(grid_model, fcl_model):
    rng = np.random.default_rng(3)
    lo, hi = np.array(NOGO_BOX["min"]), np.array(NOGO_BOX["max"])
    in_box = rng.uniform(lo + 0.02, hi - 0.02, size=(300, 3))
    lo_g, hi_g = grid_model.grid_box()
    above = np.c_[rng.uniform(-0.3, 0.3, 300), rng.uniform(-0.3, 0.3, 300), rng.uniform(0.72, hi_g[2], 300)]
    for model in (grid_model, fcl_model):
        f = lookup_for(model)
        assert np.all(f(in_box) < 0), model.method
        assert np.all(f(above) < 0), model.method
    # analytic values: box centre depth, halfspace distance
    c = 0.5 * (lo + hi)
    assert np.isclose(nogo_signed_distance(c[None], [NOGO_BOX])[0], -0.15)
    assert np.isclose(nogo_signed_distance(np.array([[0, 0, 0.5]]), grid_model.no_go)[0], 0.2)


def test_open_mesh_is_a_thin_shell(grid_model):
    i = grid_model.obstacle_names.index("plate")
    assert not grid_model.watertight[i] and all(grid_model.watertight[:i])
    f = GridSDF(grid_model.grid_origin, grid_model.spacing_m, grid_model.grid)
    # both sides of the plate are outside, at the distance to the plate
    pts = np.array([[0.0, -0.55, 0.0], [0.0, -0.65, 0.0]])
    assert np.allclose(f(pts), 0.05, atol=0.01)


def test_outside_the_grid_is_a_lower_bound(grid_model, fcl_model):
    lo, hi = grid_model.grid_box()
    rng = np.random.default_rng(4)
    pts = rng.uniform(lo - 0.5, hi + 0.5, size=(2000, 3))
    out = np.any((pts < lo) | (pts > hi), axis=1)
    g = lookup_for(grid_model)(pts[out])
    e = lookup_for(fcl_model)(pts[out])
    assert out.sum() > 100
    assert np.all(g <= e + 1e-4)


def test_bad_inputs_are_reported(scene):
    stage = SdfGridCollision
    bad = box_scene()
    bad.no_go = [{"name": "x", "type": "sphere"}]
    with pytest.raises(InputError, match="sphere"):
        run_stage(stage, GRID_PARAMS, {"obstacles": bad, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})
    bad = box_scene()
    bad.vertices[0] = bad.vertices[0].copy()
    bad.vertices[0][0, 0] = np.nan
    with pytest.raises(InputError, match="rudder"):
        run_stage(stage, GRID_PARAMS, {"obstacles": bad, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})
    with pytest.raises(ConfigError, match="max_nodes"):
        run_stage(stage, {"spacing_m": 0.001, "max_nodes": 1000}, {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})
    with pytest.raises(ConfigError, match="motion_min_step_m"):
        run_stage(stage, {"motion_step_m": 0.01, "motion_min_step_m": 0.02}, {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})
    with pytest.raises(ConfigError, match="bounds"):
        run_stage(stage, {"bounds_min": [0, 0, 0], "bounds_max": [1, -1, 1]}, {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})


def test_explicit_bounds(scene):
    m = run_stage(SdfGridCollision,
                  {"spacing_m": 0.05, "bounds_min": [-1, -1, -1], "bounds_max": [1, 1, 1], "validation_points": 100},
                  {"obstacles": scene, "surfaces": SurfaceSet.empty(), "robot": ball_robot()})["collision"]
    assert m.grid.shape == (41, 41, 41)
    assert np.allclose(m.grid_origin, -1.0)


class TestSdfGridContract(StageContract):
    stage_cls = SdfGridCollision
    params = {"spacing_m": 0.04, "padding_m": 0.2, "validation_points": 200}

    def make_inputs(self):
        return {"obstacles": box_scene(), "surfaces": SurfaceSet.empty(), "robot": ball_robot()}


class TestFclContract(StageContract):
    stage_cls = FclCollision
    params = {"motion_step_m": 0.01}

    def make_inputs(self):
        return {"obstacles": box_scene(), "surfaces": SurfaceSet.empty(), "robot": ball_robot()}


@pytest.mark.parametrize("which", ["grid_model", "fcl_model"])
def test_rerun_log_writes_the_sdf_slice_and_no_second_copy_of_the_meshes(which, request, tmp_path):
    """The scene stage logs the obstacles and no-go regions; the collision stage only its f_SDF slice."""
    import rerun as rr
    from rerun.chunk import RrdReader

    model = request.getfixturevalue(which)
    rec = rr.RecordingStream("propcover-test", recording_id="collision-log")
    out = tmp_path / "c.rrd"
    rec.save(str(out))
    stage = SdfGridCollision() if which == "grid_model" else FclCollision()
    stage.log({"collision": model}, rec, "collision")
    rec.flush()
    del rec
    entities = {str(c.entity_path) for c in RrdReader(out).stream().to_chunks()} - {"/__properties"}
    assert entities == {"/collision/sdf_slice"}
    assert out.stat().st_size > 10_000  # a 160×160 coloured slice


def _sheet(z: float, half: float = 0.3, n: int = 7) -> SurfaceSet:
    """An open square sheet at height z facing +z (a 'surface to clean')."""
    xs = np.linspace(-half, half, n)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    V = np.c_[X.ravel(), Y.ravel(), np.full(X.size, z)]
    F = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1
            F += [[a, b, c], [a, c, d]]
    return SurfaceSet(names=["sheet"], vertices=[V], faces=[np.asarray(F, np.int64)],
                      root_vertices=[np.array([0], np.int64)])


def test_surfaces_are_obstacles_unless_an_obstacle_already_holds_them(scene):
    """The surface to clean is an obstacle for every robot body (a thin shell); one whose
    triangles an obstacle already has (a blade face on its solid) is not added twice."""
    from propcover.plugins.collision.model import make_model, with_surfaces
    from propcover.plugins.collision.sdf_grid import SdfGridParams
    from propcover.core.params import build_params

    sheet = _sheet(-0.8)
    merged, is_surface = with_surfaces(scene, sheet)
    assert merged.names[-1] == "surface:sheet" and is_surface == [False] * len(scene.names) + [True]
    same = SurfaceSet(names=["rudder_face"], vertices=[scene.vertices[0]], faces=[scene.faces[0][:10]],
                      root_vertices=[np.array([0], np.int64)])
    assert with_surfaces(scene, same)[0].names == list(scene.names)  # its triangles are the rudder's
    p = build_params(SdfGridParams, dict(GRID_PARAMS, fine_spacing_m=0.01, fine_padding_m=0.05), "collision/sdf_grid")
    model = make_model(scene, "sdf_grid", p, surfaces=sheet)
    from propcover.plugins.collision.checker import CollisionChecker

    ck = CollisionChecker(model, ball_robot())
    pts = np.array([[0.0, 0.0, -0.8 + 0.003], [0.1, -0.1, -0.8 - 0.002]])
    assert np.allclose(ck.sphere_clearance(pts[:, None, :], np.array([0.01]))[:, 0], [-0.007, -0.008], atol=1e-4)


def test_fine_grid_answers_inside_its_box_with_its_smaller_error(scene):
    """Inside the fine box the lookup is the fine grid's (error ≤ √3/2·h_fine), outside the coarse one."""
    from propcover.core.params import build_params
    from propcover.plugins.collision.checker import CollisionChecker
    from propcover.plugins.collision.model import layered_sdf, make_model
    from propcover.plugins.collision.sdf_grid import SdfGridParams

    sheet = _sheet(-0.8)
    p = build_params(SdfGridParams, dict(GRID_PARAMS, fine_spacing_m=0.01, fine_padding_m=0.05), "collision/sdf_grid")
    model = make_model(scene, "sdf_grid", p, surfaces=sheet)
    assert model.fine_grid.size and model.fine_spacing_m == 0.01
    lo = model.fine_origin
    hi = lo + 0.01 * (np.array(model.fine_grid.shape) - 1)
    assert np.all(lo <= [-0.35, -0.35, -0.85]) and np.all(hi >= [0.35, 0.35, -0.75])
    rng = np.random.default_rng(4)
    inside = rng.uniform(lo, hi, (3000, 3))
    outside = inside + [0.0, 0.0, 0.6]
    val, err = layered_sdf(model)(np.r_[inside, outside])
    from propcover.plugins.collision.model import slice_lookup
    assert np.abs(slice_lookup(model)(np.r_[inside, outside]) - val).max() < 1e-5  # the rerun slice's values
    ck = CollisionChecker(model, ball_robot())
    exact = ck.exact_sdf(np.r_[inside, outside])
    assert np.all(err[:3000] == pytest.approx(max(model.fine_error_m, np.sqrt(3) / 2 * 0.01)))
    assert np.all(err[3000:] == ck.grid_error_bound_m) and ck.grid_error_bound_m > err[0]
    assert np.all(np.abs(val - exact) <= err + 1e-6)
    # the banded query is exact where the grid cannot certify, at the fine band near the sheet
    near = np.array([[0.05, 0.02, -0.8 + 0.02]])
    assert ck.sphere_clearance(near[:, None, :], np.array([0.01]))[0, 0] == pytest.approx(0.01, abs=1e-5)


def test_bounding_box_shortcut_gives_the_exact_values_of_the_full_query(scene):
    """exact_signed_distance with the meshes' boxes answers points near a no-go region without
    a mesh query; every value must equal the full query's, bit for bit: points inside the
    no-go box and above the halfspace, inside the rudder and the shaft (negative), near and
    on the boxes' faces, and far away."""
    from propcover.plugins.collision.geometry import (BOX_BOUND_SLACK_M, MeshSDF, box_distance,
                                                      exact_signed_distance, mesh_boxes)

    mesh = MeshSDF(scene.vertices, scene.faces, [True] * len(scene.vertices))
    boxes = mesh_boxes(scene.vertices)
    rng = np.random.default_rng(7)
    P = np.concatenate([
        rng.uniform([-1.6, -1.2, -1.2], [1.6, 1.2, 1.2], size=(4000, 3)),  # everywhere, no-go included
        RUDDER_CENTER + rng.uniform(-0.6, 0.6, size=(1000, 3)) * RUDDER_EXTENTS,  # in and around the rudder
        rng.uniform(NOGO_BOX["min"], NOGO_BOX["max"], size=(500, 3)),  # inside the no-go box
        rng.uniform([-0.6, -0.1, -0.1], [0.0, 0.1, 0.1], size=(500, 3)),  # in and around the shaft
    ])
    box = box_distance(P, boxes)
    assert np.all(box[np.all((P >= boxes[0, 0]) & (P <= boxes[0, 1]), axis=1)] == 0.0)
    skipped = (box > BOX_BOUND_SLACK_M) & (nogo_signed_distance(P, scene.no_go) <= box - BOX_BOUND_SLACK_M)
    assert skipped.sum() > 500 and (~skipped).sum() > 500  # both paths are exercised
    full = exact_signed_distance(P, mesh, scene.no_go)
    short = exact_signed_distance(P, mesh, scene.no_go, boxes)
    assert np.array_equal(full, short)
    assert (full < 0).sum() > 500  # points inside meshes and no-go regions are part of it


def test_rerun_slice_values_are_the_planners_lookup(grid_model):
    """The slice reads the grids directly (no GridSDF re-layout); it shows the f_SDF the planner uses."""
    from propcover.plugins.collision.model import sdf_slice, slice_lookup

    pts, d = sdf_slice(grid_model, slice_lookup(grid_model))
    planner = np.asarray(lookup_for(grid_model)(pts), dtype=np.float64)
    assert np.abs(d - planner).max() < 1e-5
