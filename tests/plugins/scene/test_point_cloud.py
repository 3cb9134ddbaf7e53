"""scene/point_cloud: a noisy scan of the wok example (a sheet to clean and a box obstacle)
reconstructed into meshes that match the originals, and bad clouds refused clearly."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from propcover.core.errors import ConfigError, InputError
from propcover.plugins.scene.point_cloud import PointCloudSceneParams, load_point_cloud_scene

ROOT = Path(__file__).resolve().parents[3]
WOK = ROOT / "examples" / "ur5_wok" / "wok.stl"
WOK_BOX = {"name": "wok", "role": "surface", "min": [0.3, -0.05, -0.16], "max": [0.6, 0.25, -0.09],
           "toward": [0.45, 0.1, 0.5]}


def scan(tmp_path: Path, sigma_m: float = 0.001, holes: bool = False) -> tuple[Path, trimesh.Trimesh, trimesh.Trimesh]:
    """A noisy cloud (σ = ``sigma_m``) of the wok (3 mm spacing) and a 10 cm box (4 mm), plus
    50 stray points; with ``holes``, two 1.5 cm discs of the wok left unscanned."""
    rng = np.random.default_rng(0)
    wok = trimesh.load(str(WOK))
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    box.apply_translation([0.45, 0.35, -0.05])
    P = [trimesh.sample.sample_surface_even(m, int(m.area / s ** 2), seed=1)[0] for m, s in ((wok, 0.003), (box, 0.004))]
    if holes:
        for c in ([0.40, 0.10], [0.50, 0.05]):
            P[0] = P[0][np.linalg.norm(P[0][:, :2] - c, axis=1) > 0.015]
    P = np.vstack(P)
    P = P + rng.normal(scale=sigma_m, size=P.shape)
    P = np.vstack([P, rng.uniform([0.2, -0.2, -0.3], [0.8, 0.5, 0.2], size=(50, 3))])
    path = tmp_path / "scan.xyz"
    np.savetxt(path, P, fmt="%.6f")
    return path, wok, box


def distances(mesh: trimesh.Trimesh, P: np.ndarray) -> np.ndarray:
    import open3d as o3d

    s = o3d.t.geometry.RaycastingScene()
    s.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)), o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    return s.compute_distance(o3d.core.Tensor(np.asarray(P, np.float32))).numpy()


def nearest_normals(mesh: trimesh.Trimesh, P: np.ndarray) -> np.ndarray:
    """The normal of the mesh's triangle nearest each point."""
    import open3d as o3d

    s = o3d.t.geometry.RaycastingScene()
    s.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)), o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    ids = s.compute_closest_points(o3d.core.Tensor(np.asarray(P, np.float32)))["primitive_ids"].numpy()
    return np.asarray(mesh.face_normals)[ids]


@pytest.mark.parametrize("holes", [False, True])
def test_noisy_scan_is_reconstructed_close_to_the_meshes(tmp_path, holes):
    path, wok, box = scan(tmp_path, holes=holes)
    surfaces, obstacles, notes = load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[WOK_BOX]))
    assert surfaces.names == ["wok"] and obstacles.names == ["object_0"]
    rec = trimesh.Trimesh(surfaces.vertices[0], surfaces.faces[0], process=False)
    # every point of the true wok is near the reconstruction (holes of 1.5 cm are bridged or left open)
    true_pts = trimesh.sample.sample_surface_even(wok, 20000, seed=2)[0]
    assert np.quantile(distances(rec, true_pts), 0.99) < (0.01 if holes else 0.006)  # an unbridged hole: ≤ its radius
    assert distances(wok, trimesh.sample.sample_surface_even(rec, 20000, seed=3)[0]).max() < 0.02
    assert rec.area == pytest.approx(wok.area, rel=0.10)
    # the triangles face the scanned side (up, into the wok)
    fn = rec.face_normals
    assert np.mean(fn[:, 2] > 0) > 0.99
    ob = trimesh.Trimesh(obstacles.vertices[0], obstacles.faces[0], process=False)
    assert ob.is_watertight
    assert distances(box, np.asarray(ob.vertices)).max() < 0.02
    assert ob.volume == pytest.approx(box.volume, rel=0.25)
    assert any("after outlier removal" in n for n in notes)


def test_the_same_scan_gives_the_same_meshes(tmp_path):
    path, _, _ = scan(tmp_path)
    a = load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[WOK_BOX]))
    b = load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[WOK_BOX]))
    for x, y in zip(a[0].vertices + a[1].vertices, b[0].vertices + b[1].vertices):
        assert np.array_equal(x, y)


def test_bad_clouds_and_params_are_refused(tmp_path):
    with pytest.raises(InputError, match="path is empty"):
        load_point_cloud_scene(PointCloudSceneParams(objects=[WOK_BOX]))
    f = tmp_path / "cloud.las"
    f.write_text("x")
    with pytest.raises(InputError, match="unknown format '.las'"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(f), objects=[WOK_BOX]))
    f = tmp_path / "empty.xyz"
    f.write_text("")
    with pytest.raises(InputError, match="has no points"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(f), objects=[WOK_BOX]))
    path, _, _ = scan(tmp_path)
    far = dict(WOK_BOX, min=[5, 5, 5], max=[6, 6, 6])
    with pytest.raises(InputError, match=r"object 'wok': its box .* holds 0 points"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[far]))
    with pytest.raises(ConfigError, match="no object has role: surface"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[dict(WOK_BOX, role="obstacle")]))
    with pytest.raises(ConfigError, match="needs name, role and a region"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(path), objects=[{"name": "x"}]))


def test_the_default_scene_is_reconstructed_from_its_noisy_scan(tmp_path):
    """The default propeller scene scanned (σ = 2 mm, 3–5 mm apart, holes, strays, scanner
    normals) and reconstructed with +experiment=propeller_scan's segmentation: three two-sided
    blades, each one sheet open at the hub, near the generated blade surfaces; hub and rudder
    closed obstacles near theirs."""
    from omegaconf import OmegaConf

    from propcover.plugins.scene.generated import BSeriesRudderParams, generate
    from propcover.plugins.scene.simulated_scan import default_scene_scan, write_xyzn
    from propcover.plugins.scene.validate import boundary_loops

    P, N = default_scene_scan()
    path = tmp_path / "propeller.xyzn"
    write_xyzn(path, P, N)
    cfg = OmegaConf.to_container(OmegaConf.load(ROOT / "configs" / "experiment" / "propeller_scan.yaml").scene)
    surfaces, obstacles, _ = load_point_cloud_scene(PointCloudSceneParams(**dict(cfg, path=str(path))))
    true_s, true_o, _, _ = generate(BSeriesRudderParams())
    assert sorted(surfaces.names) == ["surface_0", "surface_1", "surface_2"]
    assert obstacles.names == ["hub", "rudder"]
    blades = [trimesh.Trimesh(V, F, process=False) for V, F in zip(true_s.vertices, true_s.faces)]
    for V, F, R in zip(surfaces.vertices, surfaces.faces, surfaces.root_vertices):
        rec = trimesh.Trimesh(V, F, process=False)
        # which blade: the one nearest the sheet's centroid
        blade = min(blades, key=lambda b: np.linalg.norm(b.vertices.mean(axis=0) - V.mean(axis=0)))
        assert rec.area == pytest.approx(blade.area, rel=0.08)  # holes, the root ring and the thin edges are open
        d_rec = distances(blade, trimesh.sample.sample_surface_even(rec, 20000, seed=3)[0])
        assert np.quantile(d_rec, 0.99) < 0.004 and d_rec.max() < 0.015
        true_pts = trimesh.sample.sample_surface_even(blade, 20000, seed=2)[0]
        far = np.hypot(true_pts[:, 1], true_pts[:, 2]) > 0.09  # beyond the root band the hub region takes
        assert np.quantile(distances(rec, true_pts[far]), 0.98) < 0.006
        # both faces: the sheet's triangles face out of the blade on both sides, as the blade's do
        # where they are nearest; one boundary loop besides the scan holes, the root at the hub
        assert np.mean(np.einsum("ij,ij->i", rec.face_normals, nearest_normals(blade, rec.triangles_center)) > 0) > 0.97
        loops = sorted(boundary_loops(F), key=len)
        assert set(loops[-1].tolist()) == set(R.tolist())
        r_root = np.hypot(V[R, 1], V[R, 2])  # the hub region ends at r = 8 cm; the faces' trimmed corners reach higher
        assert np.median(r_root) < 0.085 and r_root.max() < 0.12
    for name in ("hub", "rudder"):
        V, F = obstacles.vertices[obstacles.names.index(name)], obstacles.faces[obstacles.names.index(name)]
        true = true_o.names.index(name)
        tm = trimesh.Trimesh(true_o.vertices[true], true_o.faces[true], process=False)
        d = distances(tm, V)  # the hub's includes the blade roots inside its cylinder (≤ 8 mm out)
        assert np.median(d) < 0.003 and np.quantile(d, 0.99) < 0.015


def test_labels_and_planes_segment_a_scan(tmp_path):
    """A labelled PLY selects the wok by its label; a floor under it is taken out as a RANSAC
    plane (an open obstacle sheet) before DBSCAN, so it does not swallow the box."""
    import open3d as o3d

    path, wok, box = scan(tmp_path)
    P = np.loadtxt(path)
    rng = np.random.default_rng(5)
    floor = np.c_[rng.uniform(0.1, 0.8, (20000, 2)), np.full(20000, -0.22) + rng.normal(scale=0.001, size=20000)]
    floor[:, 1] -= 0.2
    label = (distances(wok, P) < 0.004).astype(np.int32)  # 1 = the wok, 0 = the rest
    P, label = np.vstack([P, floor]), np.r_[label, np.zeros(len(floor), np.int32)]
    pc = o3d.t.geometry.PointCloud(o3d.core.Tensor(P.astype(np.float32)))
    pc.point["label"] = o3d.core.Tensor(label[:, None])
    ply = tmp_path / "labelled.ply"
    o3d.t.io.write_point_cloud(str(ply), pc)
    wok_by_label = {"name": "wok", "role": "surface", "label": 1, "toward": [0.45, 0.1, 0.5]}
    s, o, notes = load_point_cloud_scene(PointCloudSceneParams(path=str(ply), objects=[wok_by_label], planes=1))
    assert s.names == ["wok"] and o.names == ["plane_0", "object_0"]
    rec = trimesh.Trimesh(s.vertices[0], s.faces[0], process=False)
    assert rec.area == pytest.approx(wok.area, rel=0.10)
    plane = o.vertices[0]
    assert np.abs(plane[:, 2] + 0.22).max() < 0.005 and np.ptp(plane[:, 0]) > 0.6  # the floor, flat and whole
    assert distances(box, np.asarray(o.vertices[1])).max() < 0.02  # the box, on its own
    # the same file again: the same plane (seeded RANSAC)
    s2, o2, _ = load_point_cloud_scene(PointCloudSceneParams(path=str(ply), objects=[wok_by_label], planes=1))
    assert np.array_equal(o2.vertices[0], plane)
    with pytest.raises(InputError, match="no per-point 'class' attribute"):
        load_point_cloud_scene(PointCloudSceneParams(path=str(ply), objects=[wok_by_label], label_field="class"))
    with pytest.raises(ConfigError, match="give one region"):
        PointCloudSceneParams(path=str(ply), objects=[dict(wok_by_label, min=[0, 0, 0], max=[1, 1, 1])]).validate("s")
