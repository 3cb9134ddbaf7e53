"""playback/default: the contract, the start time of the MCAP (param, the run's start, now), the
verification in its metadata, and a trajectory whose DOFs are not joints of the URDF refused
with the joint named."""
from __future__ import annotations

import os
import time

import numpy as np
import pytest

from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.simulate.artifacts import Simulation
from propcover.core.errors import ConfigError, InputError
from propcover.core.registry import REGISTRY
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.playback.default import DefaultPlayback, parse_start_time, run_start_ns
from propcover.plugins.timeparam.synthetic import synthetic_path, synthetic_robot
from propcover.plugins.timeparam.topp_ra import ToppraTimeParam
from propcover.plugins.verify.artifacts import VerifyReport


def _inputs():
    path = synthetic_path(40, n_sweeps=2)
    traj = run_stage(ToppraTimeParam, {"rate_hz": 2.0}, {"path": path, "robot": synthetic_robot()})["trajectory"]
    report = VerifyReport(passed=True, failed=[], checks=[], exact={},
                          metrics={"trajectory_time_s": traj.duration_s, "method": traj.method, "verified": True},
                          tool_t=np.zeros(0), tool_p=np.zeros((0, 3)), tool_axis=np.zeros((0, 3)),
                          tool_contact=np.zeros(0, np.int8), sphere_centers=np.zeros((0, 1, 3)),
                          sphere_radius=np.ones(1))
    return {"trajectory": traj, "robot": run_stage(REGISTRY.get("robot", "uvms"), {}, {"surfaces": SurfaceSet.empty()})["robot"], "report": report,
            "simulation": Simulation.empty()}


class TestPlaybackContract(StageContract):
    stage_cls = DefaultPlayback
    params = {"start_time": "2024-06-01T12:00:00Z"}

    def make_inputs(self):
        return _inputs()


def test_outputs_are_the_inputs():
    inputs = _inputs()
    out = run_stage(DefaultPlayback, {}, inputs)
    assert all(out[port] is inputs[port] for port in ("trajectory", "robot", "report"))


def test_start_time_forms():
    assert parse_start_time("") is None
    assert parse_start_time("2024-06-01T12:00:00Z") == 1_717_243_200_000_000_000
    assert parse_start_time("2024-06-01T14:00:00+02:00") == 1_717_243_200_000_000_000
    assert parse_start_time("2024-06-01T12:00:00") == 1_717_243_200_000_000_000  # no zone: UTC
    assert parse_start_time(1717243200.5) == 1_717_243_200_500_000_000
    with pytest.raises(ConfigError, match="playback.start_time = 'yesterday'"):
        parse_start_time("yesterday")


def test_the_mcap_starts_at_the_run_start_or_the_given_time(tmp_path):
    from mcap.reader import make_reader

    def first_log_time(folder) -> int:
        with open(folder / "trajectory.mcap", "rb") as fh:
            return make_reader(fh).get_summary().statistics.message_start_time

    inputs = _inputs()
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text("{}\n")
    started = 1_700_000_000_123_456_789
    os.utime(run / ".hydra" / "config.yaml", ns=(started, started))  # Hydra wrote it as the job started
    files = DefaultPlayback().export(inputs, run)
    assert [f.name for f in files] == ["trajectory.mcap"]
    assert run_start_ns(run) == started == first_log_time(run)
    given = DefaultPlayback(DefaultPlayback.Params(start_time="2024-06-01T12:00:00Z"))
    given.export(inputs, run)
    assert first_log_time(run) == 1_717_243_200_000_000_000
    bare = tmp_path / "bare"  # no .hydra: the time of the export
    before = time.time_ns()
    DefaultPlayback().export(inputs, bare)
    assert before <= first_log_time(bare) <= time.time_ns()
    with open(run / "trajectory.mcap", "rb") as fh:
        (meta,) = list(make_reader(fh).iter_metadata())
    assert meta.name == "propcover.verification" and meta.metadata["passed"] == "true"
    assert float(meta.metadata["trajectory_time_s"]) == inputs["trajectory"].duration_s


def test_a_dof_that_is_no_joint_of_the_urdf_is_refused():
    inputs = _inputs()
    robot = inputs["robot"]
    bad = type(robot)(**{**robot.__dict__, "urdf": robot.urdf.replace('name="axis_c"', 'name="axis_x"')})
    with pytest.raises(InputError, match="no joint 'axis_c'"):
        run_stage(DefaultPlayback, {}, {**inputs, "robot": bad})


def test_log_shows_the_robot_and_sends_the_blueprint(tmp_path):
    import rerun as rr
    from rerun.chunk import RrdReader

    rec = rr.RecordingStream("propcover", recording_id="playback-log")
    rec.save(str(tmp_path / "run.rrd"))
    inputs = _inputs()
    DefaultPlayback().log(inputs, rec, "playback")
    rec.flush()
    del rec
    reader = RrdReader(tmp_path / "run.rrd")
    entities = {str(c.entity_path) for c in reader.stream(store=reader.recordings()[0]).to_chunks()}
    assert {"/playback/joints/base_link", "/playback/joints/axis_e", "/playback/tf_static", "/"} <= entities
    assert [b.application_id for b in reader.blueprints()] == ["propcover"]


def test_start_time_is_no_part_of_the_key():
    from propcover.core.params import semantic_params

    assert semantic_params(DefaultPlayback.Params(start_time="2024-06-01T12:00:00Z")) == \
        semantic_params(DefaultPlayback.Params())
