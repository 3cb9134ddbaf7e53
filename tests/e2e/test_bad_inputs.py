"""Bad input on the real pipeline (issue #20): refused before work starts, with one error line.

Every case runs ``propcover run`` as a user would and checks the exit code, that stderr has
exactly one line starting with ``error:`` (and no traceback, no C++ ``Error:`` line), and that
nothing result-like was cached or written to the run folder. Each run takes a few seconds
(plugin imports); none computes more than the small nodes before the IK.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

ARM = Path(__file__).resolve().parents[1] / "plugins" / "robot" / "data" / "testarm.urdf"
RUN_FOLDER_OK = {".hydra", "app.log", "run.json"}  # what a refused run may leave: no results


def propcover(tmp_path: Path, *overrides: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / "propcover"
    env = {k: v for k, v in os.environ.items() if k not in ("PROPCOVER_CACHE", "PROPCOVER_PLUGIN_MODULES")}
    return subprocess.run([str(exe), "run", *overrides, f"cache.root={tmp_path / 'cache'}",
                           f"hydra.run.dir={tmp_path / 'run'}", "executor.kind=serial"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)


def cached_stages(tmp_path: Path) -> list[str]:
    """The stages with an entry in the test's cache."""
    out = []
    for m in sorted((tmp_path / "cache" / "objects").glob("*/*/manifest.json")):
        out.append(json.loads(m.read_text())["key_doc"]["stage"])
    return out


def assert_refused(p: subprocess.CompletedProcess, tmp_path: Path, pattern: str, code: int = 2,
                   may_cache: set[str] = frozenset()) -> str:
    """Exit ``code``, one ``error:`` line matching ``pattern``, nothing result-like left behind."""
    assert p.returncode == code, p.stderr[-3000:]
    assert "Traceback" not in p.stderr + p.stdout, p.stderr[-3000:]
    errors = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, p.stderr
    assert re.search(pattern, errors[0]), errors[0]
    assert not [ln for ln in p.stderr.splitlines() if ln.lstrip().startswith("Error:")], p.stderr  # C++ output
    stages = cached_stages(tmp_path)
    assert set(stages) <= set(may_cache), stages
    run = tmp_path / "run"
    if run.exists():
        assert {f.name for f in run.iterdir()} <= RUN_FOLDER_OK, sorted(f.name for f in run.iterdir())
        if (run / "run.json").exists():
            assert json.loads((run / "run.json").read_text())["status"] == "failed"
    return errors[0]


def strip_mesh(offset=(0.0, 0.0, 0.0), n: int = 8) -> trimesh.Trimesh:
    """A 0.3 m × 0.2 m open grid sheet in the x-y plane."""
    xs, ys = np.meshgrid(np.linspace(0, 0.3, n), np.linspace(0, 0.2, n), indexing="ij")
    V = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(n * n)]) + np.asarray(offset)
    ids = np.arange(n * n).reshape(n, n)
    a, b, c, d = ids[:-1, :-1].ravel(), ids[1:, :-1].ravel(), ids[1:, 1:].ravel(), ids[:-1, 1:].ravel()
    return trimesh.Trimesh(V, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]), process=False)


# ------------------------------------------------------------------ config and command line
@pytest.mark.parametrize("value", ["inf", "nan", "-inf"])
def test_non_finite_param_is_named_by_the_users_key(tmp_path, value):
    p = propcover(tmp_path, f"paper.tau_p_m={value}")
    assert_refused(p, tmp_path,
                   r"^error: paper\.tau_p_m \(used as ik\.tau_p_m\) = -?(inf|nan) is not a finite number$")
    assert not (tmp_path / "cache").exists()


def test_non_finite_value_inside_a_list_param(tmp_path):
    p = propcover(tmp_path, "ik.A_diag=[1,1,1,1,1,1,1,1,1,inf]")
    assert_refused(p, tmp_path, r"^error: ik\.A_diag\[9\] = inf is not a finite number$")


def test_interpolated_value_out_of_range_is_named_by_the_users_key(tmp_path):
    p = propcover(tmp_path, "paper.tau_p_m=-1")
    assert_refused(p, tmp_path, r"^error: paper\.tau_p_m \(used as ik\.tau_p_m\) = -1\.0 is out of range: "
                                r"it must be > 0\.0$")


def test_unknown_group_option_names_group_value_and_options(tmp_path):
    p = propcover(tmp_path, "gtsp=nonexistent")
    assert_refused(p, tmp_path, r"^error: gtsp=nonexistent: config group 'gtsp' has no option 'nonexistent'; "
                                r"available: glns, lkh_noon_bean, windowed$")
    assert not (tmp_path / "run").exists()  # refused before Hydra made the run folder


def test_unknown_key_and_sweep_without_m_are_one_line(tmp_path):
    assert_refused(propcover(tmp_path, "colour=red"), tmp_path,
                   r"^error: the config does not compose: Could not override 'colour'")
    assert_refused(propcover(tmp_path, "paper.tau_p_m=0.005,0.01"), tmp_path,
                   r"^error: paper\.tau_p_m=0\.005,0\.01: a list of values is a sweep; run it with `propcover run -m")


def test_callback_on_the_command_line_runs_nothing(tmp_path):
    p = propcover(tmp_path, "+hydra.callbacks.x._target_=os.makedirs", "+hydra.callbacks.x.name=made_by_config")
    assert_refused(p, tmp_path, r"^error: hydra\.callbacks\.x \(_target_ = 'os\.makedirs'\): propcover runs only the "
                                r"Hydra callbacks it ships \(sweep_status\)")
    assert not (tmp_path / "made_by_config").exists()
    assert not (tmp_path / "run").exists()


def test_callback_in_a_config_file_runs_nothing(tmp_path):
    conf = tmp_path / "conf" / "experiment"
    conf.mkdir(parents=True)
    (conf / "evil.yaml").write_text("# @package _global_\nhydra:\n  callbacks:\n    evil:\n"
                                    "      _target_: os.makedirs\n      name: made_by_config\n")
    p = propcover(tmp_path, f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "+experiment=evil")
    assert_refused(p, tmp_path, r"^error: hydra\.callbacks\.evil \(_target_ = 'os\.makedirs'\)")
    assert not (tmp_path / "made_by_config").exists()


def test_target_beside_plugin_is_refused_not_ignored(tmp_path):
    p = propcover(tmp_path, "+gtsp._target_=os.system")
    assert_refused(p, tmp_path, r"^error: gtsp\._target_ = 'os\.system': a config may not name Python to run")
    conf = tmp_path / "conf" / "gtsp"
    conf.mkdir(parents=True)
    (conf / "sneaky.yaml").write_text("plugin: glns\n_target_: os.system\n")
    p = propcover(tmp_path, f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "gtsp=sneaky")
    assert_refused(p, tmp_path, r"^error: gtsp\._target_ = 'os\.system'")


def test_launcher_target_other_than_the_installed_ones_is_refused(tmp_path):
    p = propcover(tmp_path, "hydra.launcher._target_=os.system")
    assert_refused(p, tmp_path, r"^error: hydra\.launcher\._target_ = 'os\.system'")


# ----------------------------------------------------------------------------- user files
def test_malformed_urdf_gets_our_message_only_and_caches_nothing(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>\n")
    p = propcover(tmp_path, "robot=urdf", f"robot.urdf_path={bad}")
    assert_refused(p, tmp_path, r"^error: robot \(robot/urdf\): robot URDF '.*bad\.urdf' is not well-formed XML: "
                                r"no element found: line 2")
    assert not (tmp_path / "cache").exists()  # the scene node was cached before the URDF failed, before #20


def test_urdf_urdfdom_refuses_is_one_line_without_its_cpp_output(tmp_path):
    bad = tmp_path / "orphan.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
                   "<child link='b'/></joint></robot>\n")
    p = propcover(tmp_path, "robot=urdf", f"robot.urdf_path={bad}")
    assert_refused(p, tmp_path, r"pinocchio cannot build a model from the URDF: Failed to build tree: child link "
                                r"\[b\] of joint \[j\] not found$")
    assert "model.cpp" not in p.stderr


def test_urdf_without_the_named_tool_frame_caches_nothing(tmp_path):
    p = propcover(tmp_path, "robot=urdf", f"robot.urdf_path={ARM}", "robot.tool_frame=tool0",
                  "robot.floating_base=false")
    assert_refused(p, tmp_path, r"robot/urdf\.tool_frame = 'tool0' is not a frame of .*testarm\.urdf")
    assert not (tmp_path / "cache").exists()


def test_two_crossing_surfaces_in_one_file_are_refused_before_anything_runs(tmp_path):
    a = strip_mesh()
    b = a.copy()
    b.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0], [0, 0.1, 0]))
    path = tmp_path / "two_blades.stl"
    trimesh.util.concatenate([a, b]).export(path)
    p = propcover(tmp_path, "scene=files", f"scene.surfaces=[{path}]")
    assert_refused(p, tmp_path, r"^error: scene \(scene/files\): surface 'two_blades' \(.*two_blades\.stl\): the mesh "
                                r"intersects itself \(\d+ pair\(s\) of triangles cross.*\) and has 2 separate parts "
                                r"\(98, 98 triangles\)")
    assert not (tmp_path / "cache").exists()


def test_unreachable_surface_stops_at_the_ik_with_counts_and_caches_no_ik(tmp_path):
    """A surface 50 m from the robot: IK said '30 of 30 points removed', then IndexError in build_hl."""
    far = tmp_path / "far.stl"
    strip_mesh(offset=(50.0, 0.0, 0.0)).export(far)
    box = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.2, 0.2, 0.2)).export(box)
    p = propcover(tmp_path, "scene=files", f"scene.surfaces=[{far}]", f"scene.obstacles=[{box}]")
    assert_refused(p, tmp_path, r"^error: ik \(ik/batched_dls\): no sample point has a valid IK solution: all \d+ "
                                r"points are out of the robot's reach, 4\d\.\d\d m or more from the vehicle's position "
                                r"limits .*move the surfaces",
                   may_cache={"scene/files", "robot/uvms", "collision/sdf_grid", "sampler/isoline",
                              "connectivity/ball_pivoting", "clusterer/affinity_propagation"})
    assert json.loads((tmp_path / "run" / "run.json").read_text())["order"][-1] == "clusters"
