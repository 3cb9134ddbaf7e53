"""sampler/targets: the user's target points or poses, projected onto the surfaces to clean."""
from __future__ import annotations

import numpy as np
import pytest

from propcover.core.errors import InputError
from propcover.core.registry import REGISTRY
from propcover.core.testing import run_stage
from propcover.plugins.sampler.targets import TargetsParams, project_targets, quaternion_axis, read_targets
from propcover.plugins.scene.artifacts import SurfaceSet


def plate(z: float = 0.0, flip: bool = False) -> SurfaceSet:
    """A 0.2 m square plate in the plane z, triangles facing +z (or −z), root along x = −0.1."""
    n = 11
    xs = np.linspace(-0.1, 0.1, n)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    V = np.c_[X.ravel(), Y.ravel(), np.full(n * n, z)]
    F = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = i * n + j, (i + 1) * n + j, (i + 1) * n + j + 1, i * n + j + 1
            F += [[a, b, c], [a, c, d]]
    F = np.array(F, dtype=np.int64)
    if flip:
        F = F[:, ::-1]
    return SurfaceSet(names=["plate"], vertices=[V], faces=[F], root_vertices=[np.arange(n, dtype=np.int64)])


def write(tmp_path, text: str):
    f = tmp_path / "t.csv"
    f.write_text(text)
    return f


def test_points_with_normals_are_projected_and_keep_their_order(tmp_path):
    f = write(tmp_path, "# my targets\nx,y,z,nx,ny,nz\n0.0,0.0,0.002,0,0,1\n0.05,0.02,-0.001,0,0.1,1\n-0.05,0.0,0.0,0,0,2\n")
    out = run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f)}, {"surfaces": plate()})["samples"]
    assert len(out) == 3
    np.testing.assert_allclose(out.points[:, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(out.points[:, :2], [[0.0, 0.0], [0.05, 0.02], [-0.05, 0.0]], atol=1e-9)
    np.testing.assert_allclose(out.normals, [[0, 0, 1]] * 3, atol=1e-9)  # the mesh's normals
    assert np.all(out.isoline_id == -1)
    # φ: geodesic distance from the root edge x = −0.1
    np.testing.assert_allclose(out.phi, [0.1, 0.15, 0.05], atol=0.01)
    assert out.spacing_m == pytest.approx(np.median([0.05, np.hypot(0.05, 0.02), 0.05]), rel=0.3)


def test_pose_file_uses_minus_the_pose_axis_as_the_normal(tmp_path):
    # tool z pointing down (−z world): a rotation of π about x, quaternion (1, 0, 0, 0)
    f = write(tmp_path, "time,target-POS_X,target-POS_Y,target-POS_Z,target-ROT_X,target-ROT_Y,target-ROT_Z,target-ROT_W\n"
                        "0,0.0,0.0,0.001,1,0,0,0\n1,0.03,0.0,0.0,1,0,0,0\n")
    t = read_targets(f)
    assert t.layout == "poses"
    np.testing.assert_allclose(t.normals, [[0, 0, 1], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(quaternion_axis(np.array([[0, 0, 0, 1.0]]), "-y"), [[0, -1, 0]])
    out = run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f), "spacing_m": 0.03}, {"surfaces": plate()})
    assert len(out["samples"]) == 2 and out["samples"].spacing_m == 0.03
    # the same poses with the tool's x axis as the approach axis face sideways: refused
    with pytest.raises(InputError, match=r"2 of 2 targets on 'plate' have a pose axis .* off the surface's outward normal"):
        run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f), "pose_axis": "x"}, {"surfaces": plate()})


def test_targets_off_the_surface_or_on_its_other_side_are_refused(tmp_path):
    f = write(tmp_path, "x,y,z\n0,0,0\n0.02,0,0.3\n0.04,0,0\n")
    with pytest.raises(InputError, match=r"1 of 3 targets lie farther than max_offset_m = 0.005 m .* line 3 .* 0.3000 m "
                                         r"away. Check units_scale"):
        run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f)}, {"surfaces": plate()})
    f = write(tmp_path, "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0.02,0,0,0,0,1\n")
    with pytest.raises(InputError, match="face the other side"):
        run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f)}, {"surfaces": plate(flip=True)})
    # millimetres with units_scale
    f = write(tmp_path, "x,y,z\n0,0,0\n20,0,0\n")
    out = run_stage(REGISTRY.get("sampler", "targets"), {"path": str(f), "units_scale": 0.001}, {"surfaces": plate()})
    np.testing.assert_allclose(out["samples"].points[1], [0.02, 0, 0], atol=1e-9)


@pytest.mark.parametrize("text, message", [
    ("a,b,c\n1,2,3\n", "header 'a,b,c' is neither"),
    ("x,y,z\n", "has no header and data rows"),
    ("x,y,z\n0,0,zero\n", r"line 2: expected numbers in columns \['x', 'y', 'z'\]"),
    ("x,y,z\n0,0,nan\n", "line 2: non-finite value"),
    ("x,y,z,nx,ny,nz\n0,0,0,0,0,0\n", "line 2: the normal is zero"),
    ("# tau_p_m: tight\nx,y,z\n0,0,0\n", "line 1: tau_p_m must be a number, got 'tight'"),
    ("x,y,z,tau_o\n0,0,0,0.1\n0.1,0,0,-1\n", "line 3: tau_o = -1 must be > 0"),
    ("time,target-POS_X,target-POS_Y,target-POS_Z,target-ROT_X,target-ROT_Y,target-ROT_Z,target-ROT_W\n0,0,0,0,1,1,0,0\n",
     "line 2: the quaternion .* is not a unit quaternion"),
])
def test_bad_target_files_get_one_clear_message(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        read_targets(write(tmp_path, text))


def test_missing_file_and_empty_path():
    with pytest.raises(InputError, match="unreadable"):
        read_targets("/nonexistent/targets.csv")
    with pytest.raises(InputError, match="path is empty"):
        project_targets(read_targets(""), plate(), TargetsParams(), "")


def test_a_file_s_tolerances_must_be_met_by_the_run(tmp_path):
    from propcover.core.errors import ConfigError
    from propcover.plugins.sampler.targets import check_tolerances

    text = "# tau_p_m: 0.003\nx,y,z,tau_o\n0.0,0.0,0.0,0.15\n0.05,0.0,0.0,0.1\n-0.05,0.0,0.0,0.2\n"
    f = write(tmp_path, text)
    t = read_targets(f)
    np.testing.assert_allclose(t.tau_p_m, 0.003) and np.testing.assert_allclose(t.tau_o, [0.15, 0.1, 0.2])
    with pytest.raises(ConfigError, match=r"asks for tau_p_m ≤ 0.003 m \(line 1\), but the run's is 0.005 m: run "
                                          r"with paper.tau_p_m=0.003"):
        check_tolerances(t, 0.005, 0.05, str(f))
    with pytest.raises(ConfigError, match=r"asks for tau_o ≤ 0.1 \(line 4\).*paper.tau_o=0.1"):
        check_tolerances(t, 0.002, 0.2, str(f))
    notes = check_tolerances(t, 0.003, 0.1, str(f))
    assert len(notes) == 2 and "met by the run's" in notes[0]
    # the stage refuses before computing anything; a file without tolerances asks nothing
    with pytest.raises(ConfigError, match="paper.tau_p_m=0.003"):
        REGISTRY.get("sampler", "targets")(TargetsParams(path=str(f))).validate()
    assert check_tolerances(read_targets(write(tmp_path, "x,y,z\n0,0,0\n0.1,0,0\n")), 0.005, 0.2, "f") == []
    # a column in millimetres is scaled with the positions
    mm = read_targets(write(tmp_path, "x,y,z,tau_p_m\n0,0,0,2\n100,0,0,3\n"), units_scale=0.001)
    np.testing.assert_allclose(mm.tau_p_m, [0.002, 0.003])
