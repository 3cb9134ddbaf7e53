"""scene/files: user meshes from STL/OBJ/PLY, and one bad-input test per validation check."""
from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh

from propcover.core.errors import ConfigError, InputError
from propcover.core.executors import SerialExecutor
from propcover.core.params import build_params
from propcover.core.progress import quiet
from propcover.core.stage import StageContext
from propcover.core.testing import StageContract
from propcover.plugins.scene import validate as val
from propcover.plugins.scene.files import FilesScene, FilesSceneParams


def strip(n: int = 6, width: float = 0.2, length: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """An open rectangular grid surface in the x-y plane (root: the edge x = 0)."""
    xs, ys = np.meshgrid(np.linspace(0, length, n), np.linspace(0, width, n), indexing="ij")
    V = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(n * n)])
    ids = np.arange(n * n).reshape(n, n)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[1:, :-1].ravel(), ids[1:, 1:].ravel(), ids[:-1, 1:].ravel()
    return V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def write(path: Path, V: np.ndarray, F: np.ndarray) -> str:
    trimesh.Trimesh(V, F, process=False).export(path)
    return str(path)


def write_obj(path: Path, V, F) -> str:
    """A plain OBJ written by hand (any values, including nan, and bad faces)."""
    lines = [f"v {x} {y} {z}" for x, y, z in V] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in F]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def run_files(params: dict) -> tuple[dict, list[str]]:
    """Run the stage; return (outputs, the notes it gave the user)."""
    p = build_params(FilesSceneParams, params, "scene/files")
    ctx = StageContext(node="scene", executor=SerialExecutor(), progress=quiet())
    return FilesScene(p).run({}, ctx), ctx.messages


class TestFilesContract(StageContract):
    stage_cls = FilesScene

    @classmethod
    def setup_class(cls):
        cls.tmp = Path(tempfile.mkdtemp(prefix="propcover_scene_files_"))
        V, F = strip()
        box = trimesh.creation.box(extents=(0.3, 0.2, 0.1))
        cls.params = {
            "surfaces": [{"path": write(cls.tmp / "blade.stl", V, F), "name": "blade"}],
            "obstacles": [write(cls.tmp / "box.ply", box.vertices, box.faces)],
            "no_go": [{"name": "hull", "type": "halfspace", "normal": [-1, 0, 0], "offset": 0.5}],
        }

    @classmethod
    def teardown_class(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def make_inputs(self):
        return {}


# ------------------------------------------------------------------------------ good input
def test_reads_stl_obj_ply_with_roots_and_scale(tmp_path):
    V, F = strip()
    (tmp_path / "root.txt").write_text("0, 1, 2 3\n4 5\n")  # the x = 0 edge of the OBJ's vertex list
    box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    out, notes = run_files({
        "surfaces": [
            write(tmp_path / "a.stl", V * 1000, F),  # bare path, in millimetres
            {"path": write_obj(tmp_path / "b.obj", V * 1000, F), "root": {"vertex_file": str(tmp_path / "root.txt")}},
            {"path": write(tmp_path / "c.ply", V * 1000, F), "name": "cee", "root": {"near": [0.3, 0.1, 0.0]}},
        ],
        "obstacles": [{"path": write(tmp_path / "box.stl", box.vertices * 1000, box.faces), "name": "rudder"}],
        "units_scale": 0.001,
    })
    s, o = out["surfaces"], out["obstacles"]
    assert s.names == ["a", "b", "cee"] and o.names == ["rudder"]
    assert notes == []
    for Vs, Fs in zip(s.vertices, s.faces):
        assert len(Vs) == 36 and len(Fs) == 50  # STL corners merged back into 36 vertices
        assert np.allclose(Vs.max(0), [0.3, 0.2, 0.0])
    # largest boundary loop = the whole rim (STL); ids from the file (OBJ); loop near a point (PLY)
    assert len(s.root_vertices[0]) == 20
    assert np.allclose(s.vertices[1][s.root_vertices[1], 0], 0.0) and len(s.root_vertices[1]) == 6
    assert len(s.root_vertices[2]) == 20  # the strip has one boundary loop: its rim
    assert trimesh.Trimesh(o.vertices[0], o.faces[0]).is_watertight


def test_export_writes_named_files(tmp_path):
    V, F = strip()
    out, _ = run_files({"surfaces": [{"path": write(tmp_path / "s.stl", V, F), "name": "blade_x"}],
                        "obstacles": [{"path": write(tmp_path / "o.stl", V + [0, 0, 1], F), "name": "plate"}]})
    written = FilesScene(build_params(FilesSceneParams, {}, "f")).export(out, tmp_path / "run")
    assert sorted(p.name for p in written) == ["blade_x.stl", "no_go.json", "plate.stl"]


# ------------------------------------------------------------------------- one per check
def test_missing_file_names_it(tmp_path):
    with pytest.raises(InputError, match=r"nope\.stl: file not found"):
        run_files({"surfaces": [str(tmp_path / "nope.stl")]})


def test_unsupported_format(tmp_path):
    p = tmp_path / "blade.step"
    p.write_text("ISO-10303-21;")
    with pytest.raises(InputError, match=r"blade\.step: unsupported mesh format"):
        run_files({"surfaces": [str(p)]})


def test_empty_file(tmp_path):
    p = tmp_path / "empty.stl"
    p.write_bytes(b"")
    with pytest.raises(InputError, match=r"empty\.stl: the file is empty"):
        run_files({"surfaces": [str(p)]})


def test_unreadable_file(tmp_path):
    p = tmp_path / "broken.ply"
    p.write_text("ply\nformat ascii 1.0\nelement vertex many\nend_header\n")
    with pytest.raises(InputError, match=r"broken\.ply: cannot read the mesh"):
        run_files({"surfaces": [str(p)]})


def test_file_without_triangles(tmp_path):
    p = tmp_path / "points.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(InputError, match=r"points\.obj: no triangles"):
        run_files({"surfaces": [str(p)]})


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nan_or_inf_vertices(tmp_path, bad):
    V, F = strip()
    V[7, 1] = bad
    p = write_obj(tmp_path / "bad.obj", V, F)
    for params in ({"surfaces": [p]}, {"surfaces": [write(tmp_path / "ok.stl", *strip())], "obstacles": [p]}):
        with pytest.raises(InputError, match=r"bad\.obj: NaN or infinite vertex coordinates.*vertex 7"):
            run_files(params)


def test_degenerate_triangles_error_on_surface_warn_on_obstacle(tmp_path):
    V, F = strip()
    V = np.vstack([V, [[0.5, 0.5, 0.0], [0.6, 0.5, 0.0], [0.7, 0.5, 0.0]]])  # three collinear points
    F = np.vstack([F, [[36, 37, 38]]])
    p = write_obj(tmp_path / "flat.obj", V, F)
    with pytest.raises(InputError, match=r"flat\.obj.*1 degenerate \(zero-area\) triangles"):
        run_files({"surfaces": [p]})
    out, notes = run_files({"surfaces": [write(tmp_path / "ok.stl", *strip())], "obstacles": [p]})
    assert any("flat.obj" in n and "dropped 1 degenerate" in n for n in notes), notes
    assert len(out["obstacles"].faces[0]) == len(F) - 1


def test_non_manifold_edges_error_on_surface_warn_on_obstacle(tmp_path):
    V, F = strip()
    V = np.vstack([V, [[0.0, 0.0, 0.1], [0.0, 0.0, -0.1]]])
    a, b = F[0, 0], F[0, 1]  # two extra triangles on the edge a-b: four triangles share it
    F = np.vstack([F, [[a, b, 36], [b, a, 37]]])
    p = write_obj(tmp_path / "fin.obj", V, F)
    with pytest.raises(InputError, match=r"fin\.obj.*non-manifold edges"):
        run_files({"surfaces": [p]})
    _, notes = run_files({"surfaces": [write(tmp_path / "ok.stl", *strip())], "obstacles": [p]})
    assert any("fin.obj" in n and "non-manifold" in n for n in notes), notes


def test_open_obstacle_warns_not_watertight(tmp_path):
    V, F = strip()
    _, notes = run_files({"surfaces": [write(tmp_path / "ok.stl", V, F)],
                          "obstacles": [write(tmp_path / "sheet.stl", V, F)]})
    assert any("sheet.stl" in n and "not watertight" in n for n in notes), notes


def test_absurd_scale_warns_with_bounding_box(tmp_path):
    V, F = strip()
    _, notes = run_files({"surfaces": [write(tmp_path / "mm.stl", V * 1000, F)]})  # 300 m long
    assert len(notes) == 1
    assert "mm.stl" in notes[0] and "bounding box" in notes[0] and "units_scale: 0.001" in notes[0]
    assert "300.0" in notes[0]
    _, notes = run_files({"surfaces": [write(tmp_path / "tiny.stl", V * 0.01, F)]})  # 3 mm
    assert len(notes) == 1 and "tiny.stl" in notes[0] and "smaller than 1 cm" in notes[0]


def test_no_root_curve_on_a_closed_surface(tmp_path):
    box = trimesh.creation.box(extents=(0.3, 0.2, 0.1))
    p = write(tmp_path / "closed.stl", box.vertices, box.faces)
    with pytest.raises(InputError, match=r"closed\.stl.*no root curve found"):
        run_files({"surfaces": [p]})
    with pytest.raises(InputError, match=r"closed\.stl.*no root curve found"):
        run_files({"surfaces": [{"path": p, "root": {"near": [0, 0, 0]}}]})


def test_bad_root_vertex_files(tmp_path):
    V, F = strip()
    p = write_obj(tmp_path / "s.obj", V, F)
    (tmp_path / "empty.txt").write_text("\n")
    (tmp_path / "far.txt").write_text("0 1 99\n")
    (tmp_path / "words.txt").write_text("root edge\n")
    cases = {"empty.txt": "no root curve found", "far.txt": r"must be in 0…35", "words.txt": "integers",
             "missing.txt": "cannot read the root vertex file"}
    for name, msg in cases.items():
        with pytest.raises(InputError, match=msg):
            run_files({"surfaces": [{"path": p, "root": {"vertex_file": str(tmp_path / name)}}]})


def test_config_errors(tmp_path):
    V, F = strip()
    p = write(tmp_path / "s.stl", V, F)
    with pytest.raises(ConfigError, match="unknown key"):
        build_params(FilesSceneParams, {"surfaces": [{"path": p, "colour": "red"}]}, "scene")
    with pytest.raises(ConfigError, match="unique"):
        build_params(FilesSceneParams, {"surfaces": [p, {"path": p}]}, "scene")
    with pytest.raises(ConfigError, match="no_go"):
        build_params(FilesSceneParams, {"surfaces": [p], "no_go": [{"type": "box", "min": [0, 0, 0], "max": [1, 1]}]},
                     "scene")
    with pytest.raises(ConfigError, match="below max"):
        val.check_no_go([{"type": "box", "min": [0, 0, 0], "max": [1, -1, 1]}], "no_go")
    with pytest.raises(ConfigError, match="root"):
        run_files({"surfaces": [{"path": p, "root": "smallest"}]})
    with pytest.raises(InputError, match="surfaces is empty"):
        run_files({"surfaces": []})
    with pytest.raises(ConfigError, match="units_scale"):
        build_params(FilesSceneParams, {"surfaces": [p], "units_scale": 0.0}, "scene")


def test_merge_keeps_first_occurrence_order():
    V = np.array([[1.0, 0, 0], [0, 0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    F = np.array([[0, 1, 3], [2, 3, 1]])
    Vm, Fm, old_to_new = val.merge_duplicates(V, F)
    assert np.array_equal(Vm, V[[0, 1, 3]])
    assert old_to_new.tolist() == [0, 1, 0, 2]
    assert Fm.tolist() == [[0, 1, 2], [0, 2, 1]]


# ------------------------------------------------ one sheet per surface (issue #20)
def crossing_strips() -> tuple[np.ndarray, np.ndarray]:
    """Two copies of the strip in one mesh, the second turned 90° about the x axis through the
    strip's centre line, so the copies cross along it (as two blade copies crossing at 90°)."""
    V, F = strip()
    c = np.array([0.0, 0.1, 0.0])
    W = (V - c) @ np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]) + c
    return np.vstack([V, W]), np.vstack([F, F + len(V)])


def twisted_loop(n: int = 60, m: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """One connected sheet that winds 1.1 times round a circle while its cross-section turns
    from +45° to −45°: the overlapping ends cross each other (an X in cross-section)."""
    th = np.linspace(0.0, 2.2 * np.pi, n)
    s = np.linspace(-0.03, 0.03, m)
    alpha = np.pi / 4 - th / (2 * np.pi) * (np.pi / 2)
    T, S = np.meshgrid(th, s, indexing="ij")
    A = np.meshgrid(alpha, s, indexing="ij")[0]
    r = 0.1 + S * np.sin(A)
    V = np.column_stack([(r * np.cos(T)).ravel(), (r * np.sin(T)).ravel(), (S * np.cos(A)).ravel()])
    ids = np.arange(n * m).reshape(n, m)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[1:, :-1].ravel(), ids[1:, 1:].ravel(), ids[:-1, 1:].ravel()
    return V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def test_two_crossing_copies_in_one_file_are_refused(tmp_path):
    p = write(tmp_path / "two_blades.stl", *crossing_strips())
    with pytest.raises(InputError, match=r"two_blades\.stl.*the mesh intersects itself \(\d+ pair\(s\) of triangles "
                                         r"cross, first: triangles \d+ and \d+\) and has 2 separate parts "
                                         r"\(50, 50 triangles\).*a file of its own"):
        run_files({"surfaces": [p]})


def test_separate_parts_in_one_file_are_refused(tmp_path):
    V, F = strip()
    p = write(tmp_path / "apart.stl", np.vstack([V, V + [0.0, 0.0, 0.5]]), np.vstack([F, F + len(V)]))
    with pytest.raises(InputError, match=r"apart\.stl.*the mesh has 2 separate parts \(50, 50 triangles\)"):
        run_files({"surfaces": [p]})
    _, notes = run_files({"surfaces": [write(tmp_path / "ok.stl", *strip())], "obstacles": [p]})  # obstacles may
    assert not any("separate parts" in n for n in notes)


def test_a_sheet_crossing_itself_is_refused(tmp_path):
    V, F = twisted_loop()
    assert len(val.mesh_parts(F, len(V))) == 1
    p = write_obj(tmp_path / "loop.obj", V, F)
    with pytest.raises(InputError, match=r"loop\.obj.*the mesh intersects itself \(\d+ pair\(s\).*cross"):
        run_files({"surfaces": [p]})


def _segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Closest distance of segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = d1 @ d1, d2 @ d2, d2 @ r
    c, b = d1 @ r, d1 @ d2
    den = a * e - b * b
    s = np.clip((b * f - c * e) / den, 0, 1) if den > 1e-300 else 0.0
    t = (b * s + f) / e
    if t < 0:
        t, s = 0.0, np.clip(-c / a, 0, 1)
    elif t > 1:
        t, s = 1.0, np.clip((b - c) / a, 0, 1)
    return float(np.linalg.norm(p1 + d1 * s - (p2 + d2 * t)))


def _triangles_meet(A: np.ndarray, B: np.ndarray) -> bool:
    """Some edge of A meets some edge of B (to round-off)."""
    size = max(np.ptp(A, axis=0).max(), np.ptp(B, axis=0).max())
    edges = ((0, 1), (1, 2), (2, 0))
    return min(_segment_distance(A[i], A[j], B[k], B[m]) for i, j in edges for k, m in edges) < 1e-9 * size


def test_self_intersections_agree_with_open3d():
    """Every pair Open3D finds, and only pairs that meet: extra pairs are edges meeting edges
    exactly (the crossing strips cross only there, where Open3D sees nothing)."""
    import open3d as o3d

    for V, F in (crossing_strips(), twisted_loop(), strip()):
        mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(V), o3d.utility.Vector3iVector(F))
        ref = {tuple(sorted(p)) for p in np.asarray(mesh.get_self_intersecting_triangles()).tolist()}
        mine = {tuple(p) for p in val.self_intersections(V, F).tolist()}
        assert ref <= mine
        for a, b in mine - ref:  # they touch: some corner pair of the two triangles is within reach
            assert _triangles_meet(V[F[a]], V[F[b]]), (a, b)
    assert len(val.self_intersections(*crossing_strips())) > 0
    assert len(val.self_intersections(*twisted_loop())) > 0
    assert len(val.self_intersections(*strip())) == 0
