"""`propcover report`: Table I over synthetic sweep folders, ratios, Test 2 checks, figures,
skip rules and errors; the runner's timing merge into metrics.json; the run summary."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from toy_cli import cli

from propcover.experiments import report as results
from propcover.core.cache import Cache
from propcover.core.dag import build_pipeline
from propcover.core.errors import InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.runner import Runner
from propcover.core.stage import Stage

ANGLES = (-30.0, 0.0, 30.0)


def _stl(path: Path, V: np.ndarray, F: np.ndarray) -> None:
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.Trimesh(V, F, process=False).export(path)


def _plate() -> tuple[np.ndarray, np.ndarray]:
    V = np.array([[0, -0.1, 0.05], [0, 0.1, 0.05], [0, 0.1, 0.4], [0, -0.1, 0.4]], float)
    return V, np.array([[0, 1, 2], [0, 2, 3]])


def make_job(folder: Path, metrics: dict | None, status: str = "ok", angle: float = 0.0, experiment: str = "x",
             tool_path: bool = True) -> Path:
    """A Hydra job folder as `propcover run -m` leaves it (only what the report reads)."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(
        f"- scene.rudder_angle_deg={angle:g}\n- +experiment={experiment}\n- cache.root=/tmp/c\n")
    (folder / "run.json").write_text(json.dumps({"status": status, "error": None if status == "ok" else "boom",
                                                 "seconds": 1.0, "nodes": {}}))
    if metrics is not None:
        (folder / "metrics.json").write_text(json.dumps(metrics))
    if tool_path:
        t = np.linspace(0, 10, 41)
        p = np.column_stack([np.full_like(t, 0.01), 0.08 * np.sin(t), 0.1 + 0.025 * t])
        c = (np.arange(41) % 20 < 15).astype(int)
        np.savetxt(folder / "tool_path.csv", np.column_stack([t, p, c]), delimiter=",", header="t,x,y,z,contact",
                   comments="", fmt=["%.4f", "%.6f", "%.6f", "%.6f", "%d"])
        V, F = _plate()
        for k in range(3 if experiment == "test2" else 1):
            c_, s_ = np.cos(2 * np.pi * k / 3), np.sin(2 * np.pi * k / 3)
            R = np.array([[1, 0, 0], [0, c_, -s_], [0, s_, c_]])
            _stl(folder / "scene" / f"blade_{k}.stl", V @ R.T, F)
            _stl(folder / "scene" / f"prop_blade_{k}.stl", V @ R.T, F)
        import trimesh

        r = trimesh.creation.box(extents=(0.3, 0.05, 0.8))
        r.apply_translation((0.4, 0, 0))
        _stl(folder / "scene" / "rudder.stl", np.asarray(r.vertices), np.asarray(r.faces))
    return folder


def metrics(**kw) -> dict:
    m = {"tool_path_length_m": 10.0, "min_obstacle_distance_cm": 0.2, "sharp_turns": 50, "trajectory_time_s": 400.0,
         "covered_points": 100, "total_points": 150, "computation_time_s": 30.0, "wall_time_s": 40.0,
         "lift_offs": 2, "components": 3, "area_coverage": 0.5, "tool_path_length_contact_m": 4.0,
         "liftoff_path_length_m": 6.0, "verified": True, "method": "toppra"}
    m.update(kw)
    return m


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    # test1a: three verified jobs (sharp turns 20, 30, 40), one failed, one unverified
    for i, (a, turns, L) in enumerate(zip(ANGLES, (20, 30, 40), (7.0, 8.0, 9.0))):
        make_job(root / "test1a" / str(i), metrics(sharp_turns=turns, tool_path_length_m=L, trajectory_time_s=300.0),
                 angle=a, experiment="test1a")
    make_job(root / "test1a" / "3", None, status="failed", angle=10, experiment="test1a", tool_path=False)
    make_job(root / "test1a" / "4", metrics(sharp_turns=1000, verified=False), angle=20, experiment="test1a")
    for i, (a, turns) in enumerate(zip(ANGLES, (100, 100, 100))):
        make_job(root / "test1b" / str(i), metrics(sharp_turns=turns, tool_path_length_m=10.0,
                                                  tool_path_length_contact_m=5.0, trajectory_time_s=600.0),
                 angle=a, experiment="test1b")
    make_job(root / "test2" / "0", metrics(lift_offs=2, components=3), angle=0.0, experiment="test2")
    make_job(root / "test2" / "1", metrics(lift_offs=3, components=3), angle=30.0, experiment="test2")
    return root


@pytest.fixture(scope="module")
def rep(sweeps):
    return results.report([sweeps / "test1a", sweeps / "test1b", sweeps / "test2"], out=sweeps / "out")


def _row(md: str, label: str) -> list[str]:
    line = next(x for x in md.splitlines() if x.startswith(f"| {label} |"))
    return [c.strip() for c in line.strip("|").split("|")]


def test_table_mean_std_over_verified_jobs_only(rep):
    md = rep.markdown
    head = _row(md, "metric")
    assert head == ["metric", "test1a (ours)", "test1a (paper)", "test1b (ours)", "test1b (paper)", "test2 (ours)",
                    "test2 (paper)"]
    turns = _row(md, "# sharp turns (> 30°)")
    assert turns[1:5] == ["30 ± 10", "31 ± 3", "100 ± 0", "167 ± 4"]  # the unverified 1000 is not counted
    assert _row(md, "tool path length [m]")[1] == "8.0 ± 1.0"
    assert _row(md, "# covered / total points")[1:3] == ["100 ± 0 / 150", "129 ± 7 / 148"]
    assert _row(md, "area coverage [%]")[1] == "50.0 ± 0.0"
    assert _row(md, "jobs (verified / run)")[1] == "3 / 5"
    assert _row(md, "rudder angles [°]")[1] == "-30, 0, 30"
    assert "- test1a/3: status failed: boom" in md and "- test1a/4: not verified" in md


def test_ratios_ours_and_paper(rep):
    md = rep.markdown
    assert _row(md, "sharp turns")[1:] == ["0.30", f"{31 / 167:.2f}", "yes"]
    assert _row(md, "trajectory time")[1:] == ["0.50", f"{867 / 1710:.2f}", "yes"]
    assert _row(md, "tool path length")[1:] == ["0.80", f"{7.6 / 8.5:.2f}", "yes"]
    # the surface part alone (contact 4.0 / 5.0) against the paper's tool path length
    assert _row(md, "contact path length (paper: tool path length)")[1:] == ["0.80", f"{7.6 / 8.5:.2f}", "yes"]


def test_test2_lines(rep):
    md = rep.markdown
    assert "1 of 2 jobs pass all three checks." in md
    ok = next(x for x in md.splitlines() if "rudder 0°" in x and "lift-offs" in x)
    bad = next(x for x in md.splitlines() if "rudder 30°" in x and "lift-offs" in x)
    assert "lift-offs 2 = components − 1 = 2 ✓" in ok and "verified ✓" in ok and "> 0 ✓" in ok
    assert "lift-offs 3 ≠ components − 1 = 2 ✗" in bad


def test_files_written(rep, sweeps):
    out = sweeps / "out"
    for f in ("table.md", "table.csv", "jobs.csv", results.FIG5, results.FIG6):
        assert (out / f).stat().st_size > 0, f
    assert (out / results.FIG5).read_bytes()[:4] == b"\x89PNG"
    assert rep.notes == []
    import csv

    rows = {r["key"]: r for r in csv.DictReader((out / "table.csv").open())}
    assert float(rows["sharp_turns"]["test1a mean"]) == 30 and float(rows["sharp_turns"]["test1a std"]) == 10
    assert rows["sharp_turns"]["test1a n"] == "3" and float(rows["sharp_turns"]["test1b paper mean"]) == 167
    jobs = list(csv.DictReader((out / "jobs.csv").open()))
    assert len(jobs) == 10 and sum(int(j["counted"]) for j in jobs) == 8


def test_default_out_is_first_sweeps_parent_and_missing_sweep_skips_its_figure(sweeps, tmp_path):
    import shutil

    runs = tmp_path / "runs"
    shutil.copytree(sweeps / "test2", runs / "test2")
    r = results.report([runs / "test2"])
    assert (runs / "table.md").exists() and (runs / results.FIG6).stat().st_size > 0
    assert r.notes == [f"{results.FIG5} skipped: no test1a sweep given"]
    assert "Test 1" not in r.markdown and f"({results.FIG5} skipped: no test1a sweep given)" in r.markdown


def test_markdown_page_links_figures_and_keeps_notes(sweeps, tmp_path):
    page = tmp_path / "docs" / "results.md"
    page.parent.mkdir()
    page.write_text("# old\nold table\n" + results.KEEP_MARKER + "\n\nhand-written notes\n")
    results.report([sweeps / "test1a", sweeps / "test1b"], out=tmp_path / "docs" / "results", markdown=page,
                   figures=True)
    text = page.read_text()
    assert "old table" not in text and text.rstrip().endswith("hand-written notes")
    assert f"](results/{results.FIG5})" in text and "propcover run -m +experiment=test1a" in text
    assert "| # sharp turns (> 30°) | 30 ± 10 |" in text


def test_errors(sweeps, tmp_path):
    with pytest.raises(InputError, match="is not a folder"):
        results.report([tmp_path / "nope"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="empty: no job folder"):
        results.report([tmp_path / "empty"])
    make_job(tmp_path / "bad" / "0", None, status="failed", tool_path=False)
    make_job(tmp_path / "bad" / "1", metrics(verified=False), tool_path=False)
    with pytest.raises(InputError, match=r"bad: no verified job among 2 \(0: status failed: boom; 1: not verified"):
        results.report([tmp_path / "bad"])


def test_cli_report_and_error(sweeps, tmp_path):
    p = cli("report", str(sweeps / "test1a"), str(sweeps / "test1b"), "--out", str(tmp_path / "o"), "--angle", "30",
            cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "| # sharp turns (> 30°) | 30 ± 10 |" in p.stdout and f"{results.FIG6} skipped: no test2 sweep" in p.stdout
    assert (tmp_path / "o" / results.FIG5).exists()
    p = cli("report", str(tmp_path / "missing"), cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.strip().splitlines() == [
        f"error: {tmp_path / 'missing'} is not a folder (give a sweep folder, e.g. runs/test1a)"]
    assert "Traceback" not in p.stderr
    p = cli("report", str(sweeps / "test1a"), "--angle", "7", "--out", str(tmp_path / "o2"), cwd=tmp_path)
    assert p.returncode == 0 and "no test1b sweep given" in p.stdout


def test_run_summary(sweeps):
    """What ``propcover run`` prints: the verifier's metrics lines and where the outputs went."""
    from propcover.core.app import outputs_line
    from propcover.plugins.verify.metrics import summary_lines

    job = sweeps / "test2" / "0"
    s = "\n".join(summary_lines(json.loads((job / "metrics.json").read_text())))
    assert "  # sharp turns (> 30°)" in s and " 50\n" in s and "100 / 150" in s and "area coverage [%]" in s
    line = outputs_line(job, ["trajectory.mcap", "run.rrd", "plots/verify_tool_path.png", "scene/robot.urdf"])
    assert "run.rrd, trajectory.mcap, plots/, scene/" in line and f"propcover view {job}" in line




def param_job(folder: Path, overrides: list[str], **kw) -> Path:
    """A job of a parameter sweep (`propcover run -m +experiment=test1a ll_graph.beta=...`)."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    (folder / "run.json").write_text(json.dumps({"status": "ok", "error": None, "seconds": 1.0, "nodes": {}}))
    (folder / "metrics.json").write_text(json.dumps(metrics(**kw)))
    return folder


def test_pareto_groups_jobs_by_setting_and_marks_the_front(tmp_path):
    root = tmp_path / "beta"
    cases = {"0": (80, 7.0, 300.0), "10": (60, 7.2, 280.0), "20": (62, 7.5, 290.0), "40": (40, 8.0, 320.0)}
    k = 0
    for beta, (turns, path, time) in cases.items():
        for angle, d in ((-30, -1), (30, 1)):  # two angles per setting: mean = the case's value
            param_job(root / str(k), [f"scene.rudder_angle_deg={angle}", "+experiment=test1a",
                                      f"ll_graph.beta={beta}", "hydra.sweep.dir=x", "cache.root=/tmp/c"],
                      sharp_turns=turns + d, tool_path_length_m=path + 0.1 * d, trajectory_time_s=time + d)
            k += 1
    r = results.pareto([root], out=tmp_path / "o")
    rows = {line.split("|")[1].strip(): line for line in r.markdown.splitlines() if "ll_graph.beta=" in line}
    assert set(rows) == {f"`experiment=test1a ll_graph.beta={b}`" for b in cases}  # hydra.*, cache.*, angle ignored
    front = {b: rows[f"`experiment=test1a ll_graph.beta={b}`"].rstrip(" |").endswith("yes") for b in cases}
    assert front == {"0": True, "10": True, "20": False, "40": True}  # 20 is beaten by 10 in all three
    assert "| 2 | 60 ± 1.4 |" in rows["`experiment=test1a ll_graph.beta=10`"]
    assert (tmp_path / "o" / "pareto_sharp_turns.png").stat().st_size > 0 and not r.notes


def test_pareto_front_and_its_warnings(tmp_path):
    assert results.pareto_front([(1.0, 2.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]) == [True, True, False, True]
    param_job(tmp_path / "a" / "0", ["scene.rudder_angle_deg=0", "ll_graph.beta=1"])
    param_job(tmp_path / "b" / "0", ["scene.rudder_angle_deg=10", "ll_graph.beta=2"])
    r = results.pareto([tmp_path / "a", tmp_path / "b"], out=tmp_path / "o")
    assert any("different rudder angles" in n for n in r.notes)
    p = cli("pareto", str(tmp_path / "a"), "--out", str(tmp_path / "o2"), "--x", "no_such_metric", cwd=tmp_path)
    assert p.returncode == 2 and "no setting has all of sharp_turns, no_such_metric" in p.stderr
    assert "Traceback" not in p.stderr


def test_a_job_that_was_all_cache_hits_has_no_computation_time(tmp_path):
    """A resumed sweep re-reads its finished jobs: their run.json says every node was a hit and
    their seconds are lookups, not a computation; the table leaves them out of the times only."""
    from propcover.experiments.report import load_sweep, report

    base = {"verified": True, "tool_path_length_m": 7.0, "computation_time_s": 300.0, "wall_time_s": 310.0}
    a = make_job(tmp_path / "sw" / "0", base, angle=-30)
    b = make_job(tmp_path / "sw" / "1", dict(base, tool_path_length_m=9.0, computation_time_s=0.5, wall_time_s=9.0),
                 angle=30)
    doc = json.loads((b / "run.json").read_text())
    doc["nodes"] = {"scene": {"hit": True}, "ik": {"hit": True}}
    (b / "run.json").write_text(json.dumps(doc))
    doc["nodes"] = {"scene": {"hit": True}, "ik": {"hit": False}}
    (a / "run.json").write_text(json.dumps(doc))
    sw = load_sweep(tmp_path / "sw")
    assert sw.values("computation_time_s") == [300.0] and sw.values("wall_time_s") == [310.0]
    assert sw.values("tool_path_length_m") == [7.0, 9.0]  # the plan still counts
    report([tmp_path / "sw"], out=tmp_path / "out", figures=False)
    table = (tmp_path / "out" / "table.md").read_text()
    assert "leave out 1 job(s)" in table and "sw/1" in table


def test_figure_of_one_run_and_a_clear_error_without_a_tool_path(tmp_path):
    from propcover.experiments.report import run_figure
    from propcover.core.errors import InputError

    job = make_job(tmp_path / "run", metrics(), experiment="test2", angle=17.0)
    out = run_figure(job, tmp_path / "plan.png")
    assert out.stat().st_size > 10_000
    bare = make_job(tmp_path / "bare", metrics(), tool_path=False)
    with pytest.raises(InputError, match="no tool_path.csv: nothing to draw"):
        run_figure(bare, tmp_path / "x.png")
    with pytest.raises(InputError, match="no run.json"):
        run_figure(tmp_path, tmp_path / "y.png")
