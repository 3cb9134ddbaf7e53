"""End to end on the small scene (one blade): every stage, real plugins, verified trajectory.

This is the CI-sized run of `make run` (about a minute on 2 cores); the full three-blade
scene and the paper's sweeps are benchmarks (`make bench`, `propcover run -m +experiment=...`).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("e2e")
    exe = Path(sys.executable).parent / "propcover"
    env = {k: v for k, v in os.environ.items() if k != "PROPCOVER_CACHE"}
    p = subprocess.run([str(exe), "run", "scene=bseries_small", f"hydra.run.dir={root / 'run'}",
                        f"cache.root={root / 'cache'}"], cwd=root, env=env, capture_output=True, text=True,
                       timeout=1200)
    return root, p


def test_small_scene_runs_and_verifies(small_run):
    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    run = root / "run"
    doc = json.loads((run / "run.json").read_text())
    assert doc["status"] == "ok"
    assert doc["order"][-3:] == ["report", "simulate", "playback"]
    # every node's peak memory (core/memory.py): this process's and its workers' (the IK's pool)
    assert all(n["memory_mb"]["main"] > 50 for n in doc["nodes"].values())
    assert doc["nodes"]["ik"]["memory_mb"]["workers"] > 0
    verification = json.loads((run / "verification.json").read_text())
    assert verification["passed"] is True
    m = json.loads((run / "metrics.json").read_text())
    assert m["min_obstacle_distance_cm"] > 0 and m["verified"] is True
    assert 0 < m["area_coverage"] <= 1 and m["components"] >= 1 and m["lift_offs"] >= m["components"] - 1
    assert m["liftoff_path_length_m"] >= 0 and m["sharp_turns"] >= 0
    # the tour needs surface_pieces − 1 lift-offs; the LL-GTSP costs make it take no more than one extra
    # (an H edge where no planned G lift-off fits); this scene: 2 lift-offs, 3 pieces, 2 components
    assert m["components"] <= m["surface_pieces"] and m["surface_pieces"] - 1 <= m["lift_offs"] <= m["surface_pieces"]
    assert m["contact_time_s"] + m["liftoff_time_s"] == pytest.approx(m["trajectory_time_s"], rel=1e-6)
    assert 0 < m["computation_time_s"] and 0 < m["wall_time_s"] == pytest.approx(doc["seconds"])
    assert m["max_velocity_ratio"] <= 1.005 and m["max_acceleration_ratio"] <= 1.005
    assert 0 < m["covered_points"] <= m["total_points"]
    assert m["trajectory_time_s"] > 0 and m["tool_path_length_contact_m"] > 0
    assert "metrics of the run" in p.stdout and "trajectory.mcap" in p.stdout
    for f in ("trajectory.mcap", "trajectory.csv", "tool_path.csv", "scene/robot.urdf", "scene/limits.json", "run.rrd",
              "plots/assembly_tool_path.png", "plots/verify_tool_path.png",
              "plots/timeparam_velocity_acceleration.png", "gtsp/hl_tour.json", "gtsp/ll_tour.json"):
        assert (run / f).stat().st_size > 0, f


DOCS = Path(__file__).resolve().parents[2] / "docs" / "outputs.md"


def documented_files() -> list[str]:
    """The file patterns of docs/outputs.md's run-folder table (first column, in backticks;
    ``<name>`` stands for any name)."""
    import re

    text = DOCS.read_text()
    table = text[text.index("| file | from | what |"):text.index("A failed run writes only")]
    pats = []
    for row in table.splitlines()[2:]:
        first = row.split("|")[1] if row.startswith("|") else ""
        pats += [re.sub(r"<[^>]+>", "*", q) for q in re.findall(r"`([^`]+)`", first)]
    return pats


def test_every_file_of_the_run_is_documented_and_plainly_readable(small_run):
    """docs/outputs.md lists every file a run writes; every file has the mode of a plain write."""
    import fnmatch

    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    run = root / "run"
    pats = documented_files()
    mask = os.umask(0)
    os.umask(mask)
    for f in sorted(q for q in run.rglob("*") if q.is_file()):
        rel = f.relative_to(run).as_posix()
        assert any(fnmatch.fnmatchcase(rel, pat) for pat in pats), f"{rel} is not in docs/outputs.md"
        assert f.stat().st_mode & 0o777 == 0o666 & ~mask, f"{rel}: mode {oct(f.stat().st_mode & 0o777)}"


def test_stage_lines_say_cached_or_computed(small_run):
    root, p = small_run
    out = p.stdout + p.stderr
    assert "computed scene" in out and "(new)" in out and "(missing)" not in out
    assert "{'" not in out, "a terminal line shows a Python dict"


def check_playback_outputs(run: Path, simulated: bool = False) -> None:
    """trajectory.mcap and run.rrd of a run folder: every MCAP channel with its QoS (the ``/sim/*``
    ones only with a simulation), log times from the run's start, the robot's links through rerun's
    MCAP loader; in run.rrd the URDF robot with its joints on sim_time, the blueprint, and the
    obstacles logged once."""
    import yaml
    from mcap.reader import make_reader
    from rerun.chunk import McapReader, RrdReader

    from propcover.export.ros2_bag import CHANNELS, SIM_TOPICS

    n = len((run / "trajectory.csv").read_text().splitlines()) - 1
    with open(run / "trajectory.mcap", "rb") as fh:
        summary = make_reader(fh).get_summary()
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == set(CHANNELS) - (set() if simulated else set(SIM_TOPICS))
    for topic, c in channels.items():
        assert summary.schemas[c.schema_id].name == CHANNELS[topic][0]
        (qos,) = yaml.safe_load(c.metadata["offered_qos_profiles"])
        assert qos["reliability"] == 1 and qos["durability"] == (1 if CHANNELS[topic][1] == "transient_local" else 2)
    counts = summary.statistics.channel_message_counts
    assert {channels[t].id for t in ("/tf", "/joint_states", "/clock", "/uvms/contact_markers")} <= set(counts)
    assert all(counts[channels[t].id] == n for t in ("/tf", "/joint_states", "/clock", "/uvms/contact_markers"))
    start = (run / ".hydra" / "config.yaml").stat().st_mtime_ns  # the run's start (docs/outputs.md)
    assert summary.statistics.message_start_time == start
    assert start < (run / "run.json").stat().st_mtime_ns
    entities = {str(c.entity_path) for c in McapReader(run / "trajectory.mcap").stream().to_chunks()}
    assert any("/visual_geometries/tool_link/" in e for e in entities)  # rerun builds the robot from /robot_description
    reader = RrdReader(run / "run.rrd")
    rows: dict[str, int] = {}
    for chunk in reader.stream(store=reader.recordings()[0]).to_chunks():
        rows[str(chunk.entity_path)] = rows.get(str(chunk.entity_path), 0) + chunk.num_rows
    assert rows["/playback/joints/base_link"] == rows["/playback/joints/axis_b"] == n
    assert any(e.startswith("/playback/") and "/visual_geometries/tool_link/" in e for e in rows)
    assert not any(e.startswith("/collision/obstacles") for e in rows)  # the scene's copy only
    assert any(e.startswith("/scene/obstacles/") for e in rows)
    assert reader.blueprints()


def test_mcap_and_rerun_show_the_robot(small_run):
    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    check_playback_outputs(root / "run")


SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "check_exact_collision.py"


def test_exact_check_script_passes_on_the_exported_files(small_run):
    """Anyone can check the plan with the files we hand out: scene/robot.urdf, scene/*.stl, trajectory.csv."""
    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    out = root / "exact.json"
    c = subprocess.run([sys.executable, str(SCRIPT), str(root / "run"), "--json", str(out)], capture_output=True,
                       text=True, timeout=900)
    assert c.returncode == 0, c.stdout + c.stderr
    doc = json.loads(out.read_text())
    assert doc["passed"] and doc["samples"] > 5000
    closest = doc["closest"][0]
    assert closest["distance_m"] > 0.001  # every body, the tool body included, ≥ the 1 mm margin
    # the verifier's exact minimum agrees with the script's on the same exported body
    m = json.loads((root / "run" / "metrics.json").read_text())
    assert 100 * closest["distance_m"] == pytest.approx(min(m["min_obstacle_distance_cm"], m["min_surface_distance_cm"]),
                                                        abs=0.02)


def test_an_enlarged_tool_disk_fails_the_exact_check_with_the_pair_named(small_run):
    """The same verified trajectory, checked against a URDF whose disk is 2 cm wider: it hits the blade."""
    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    urdf = (root / "run" / "scene" / "robot.urdf").read_text()
    disk = '<cylinder radius="0.05" length="0.01"/>'
    assert urdf.count(disk) == 1
    big = root / "big_disk.urdf"
    big.write_text(urdf.replace(disk, '<cylinder radius="0.07" length="0.01"/>'))
    c = subprocess.run([sys.executable, str(SCRIPT), str(root / "run"), "--urdf", str(big)], capture_output=True,
                       text=True, timeout=900)
    assert c.returncode == 1, c.stdout + c.stderr
    assert "FAILED: tool_link_1 (tool_link) to " in c.stderr


def test_small_scene_executes_in_mujoco(small_run):
    """#25: `propcover run scene=bseries_small simulate=mujoco` on the planned run's cache: only the
    simulation and the playback compute; the plan executes under water touching nothing but the
    blade it cleans, the face on the blade ≥ 90 % of the contact time, the tool within 1 cm RMS.
    Behind the pressed face the rigid tool body is ~4 mm off the blade in the plan, so the
    controller's tracking error (~0.6 cm RMS) may let it graze that blade: allowed below 1 mm
    deep (the plan of `tour_gtsp=lkh_warm` grazes it 0.2 mm at t = 77 s); any other body, any other
    mesh, or a deeper contact fails."""
    root, p0 = small_run
    assert p0.returncode == 0, p0.stderr[-3000:]
    exe = Path(sys.executable).parent / "propcover"
    p = subprocess.run([str(exe), "run", "scene=bseries_small", "simulate=mujoco", f"hydra.run.dir={root / 'sim'}",
                        f"cache.root={root / 'cache'}"], cwd=root, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    run = root / "sim"
    doc = json.loads((run / "run.json").read_text())
    assert not doc["nodes"]["simulate"]["hit"]
    assert all(n["hit"] for name, n in doc["nodes"].items() if name not in ("simulate", "playback"))
    m = json.loads((run / "metrics.json").read_text())
    rigid = json.loads((run / "simulation.json").read_text())["obstacle_contacts"]
    rigid = [c for c in rigid if not c["robot"].endswith("(contact face)")]
    assert m["sim_robot_obstacle_contacts"] == len(rigid)
    assert all(c["robot"] == "tool_link" and c["scene"] == "prop_blade_1" and c["max_depth_m"] < 1e-3
               for c in rigid), rigid  # bseries_small cleans blade 1
    assert m["sim_contact_face_obstacle_contacts"] == 0
    assert m["sim_contact_time_share"] >= 0.9
    assert m["sim_tool_position_error_rms_cm"] <= 1.0
    assert m["sim_duration_s"] == pytest.approx(m["trajectory_time_s"], abs=0.01)
    assert 0 < m["sim_area_coverage"] <= 1 and m["sim_peak_thrust_ratio"] <= 1 and m["sim_peak_joint_effort_ratio"] <= 1
    assert m["sim_saturated_share"] < 0.05  # the actuators reach their limits only briefly
    sim = json.loads((run / "simulation.json").read_text())
    assert sim["metrics"]["sim_contact_time_share"] == m["sim_contact_time_share"]
    assert len(sim["series"]["t_s"]) == len(sim["series"]["normal_force_n"]) > 1000
    assert "simulation (computed_torque" in p.stdout
    check_playback_outputs(run, simulated=True)
    from rerun.chunk import RrdReader

    reader = RrdReader(run / "run.rrd")
    entities = {str(c.entity_path) for c in reader.stream(store=reader.recordings()[0]).to_chunks()}
    assert "/simulate/joints/sim_base_link" in entities and "/simulate/series/normal_force_n" in entities
    import fnmatch

    pats = documented_files()
    for f in sorted(q for q in run.rglob("*") if q.is_file()):
        rel = f.relative_to(run).as_posix()
        assert any(fnmatch.fnmatchcase(rel, pat) for pat in pats), f"{rel} is not in docs/outputs.md"


def test_second_run_is_all_hits(small_run):
    root, _ = small_run
    exe = Path(sys.executable).parent / "propcover"
    p = subprocess.run([str(exe), "run", "scene=bseries_small", f"hydra.run.dir={root / 'run2'}",
                        f"cache.root={root / 'cache'}"], cwd=root, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads((root / "run2" / "run.json").read_text())
    assert all(n["hit"] for n in doc["nodes"].values())
    first = json.loads((root / "run" / "run.json").read_text())
    assert {k: v["outputs"] for k, v in doc["nodes"].items()} == {k: v["outputs"] for k, v in first["nodes"].items()}
    # the exports came from the cache (core/exports.py): the same bytes as the first run's, except
    # the run's own times (metrics.json) and the bag stamped with this run's start
    assert doc["exports"] == first["exports"]
    for rel in doc["exports"]:
        if rel not in ("metrics.json", "trajectory.mcap", "run.rrd"):
            assert (root / "run2" / rel).read_bytes() == (root / "run" / rel).read_bytes(), rel


def test_rudder_change_keeps_blade_stages_cached(small_run):
    root, _ = small_run
    exe = Path(sys.executable).parent / "propcover"
    p = subprocess.run([str(exe), "run", "scene=bseries_small", "scene.rudder_angle_deg=20", "until=clusters",
                        f"hydra.run.dir={root / 'run3'}", f"cache.root={root / 'cache'}"],
                       cwd=root, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    nodes = json.loads((root / "run3" / "run.json").read_text())["nodes"]
    assert not nodes["scene"]["hit"] and nodes["scene"]["reason"] == "params: rudder_angle_deg"
    for n in ("samples", "connectivity", "clusters"):
        assert nodes[n]["hit"], n  # the propeller surfaces are unchanged by the rudder


def test_turn_causes_script_accounts_for_every_sharp_turn(small_run):
    """scripts/turn_causes.py gives each of metrics.json's sharp turns one cause (it exits 1 when the counts differ)."""
    root, p = small_run
    assert p.returncode == 0, p.stderr[-3000:]
    script = Path(__file__).resolve().parents[2] / "scripts" / "turn_causes.py"
    c = subprocess.run([sys.executable, str(script), str(root / "run")], capture_output=True, text=True, timeout=300)
    assert c.returncode == 0, c.stdout + c.stderr
    turns = json.loads((root / "run" / "metrics.json").read_text())["sharp_turns"]
    row = c.stdout.strip().splitlines()[-1].split("|")
    assert int(row[2]) == turns and sum(int(x) for x in row[3:7]) == turns
