"""The command line: clear errors without tracebacks, concurrency, multirun, cache commands."""
from __future__ import annotations

import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from toy_cli import TOY_ARGS, cli


def _no_traceback(p: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in p.stderr + p.stdout, p.stderr


def test_run_ok_writes_run_folder(toy_cli, tmp_path):
    p = toy_cli()
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "r" / "run.json").read_text())
    assert doc["status"] == "ok" and set(doc["nodes"]) == {"source", "square", "total"}
    assert (tmp_path / "r" / "run.rrd").exists()


def test_unknown_plugin_is_one_clear_error(toy_cli, tmp_path):
    p = toy_cli("toy_square.plugin=cube")
    assert p.returncode == 2
    _no_traceback(p)
    assert "unknown toy_square plugin 'cube'" in p.stderr and "square" in p.stderr
    assert "node 'square'" in p.stderr
    assert not (tmp_path / "cache" / "objects").exists()  # nothing cached


def test_import_path_target_is_refused(toy_cli):
    p = toy_cli("+toy_sum._target_=os.system", "~toy_sum.plugin")
    assert p.returncode == 2
    _no_traceback(p)
    assert "import path" in p.stderr


def test_out_of_range_param(toy_cli, tmp_path):
    p = toy_cli("toy_source.n=-5")
    assert p.returncode == 2
    _no_traceback(p)
    assert "toy_source.n = -5 is out of range" in p.stderr
    assert not (tmp_path / "cache" / "objects").exists()


def test_unknown_param(toy_cli):
    p = toy_cli("+toy_sum.colour=red")
    assert p.returncode == 2 and "unknown param(s) ['colour']" in p.stderr
    _no_traceback(p)


def _pipeline_cli(tmp_path: Path, nodes: str):
    conf = tmp_path / "conf" / "pipeline"
    conf.mkdir(parents=True)
    (conf / "bad.yaml").write_text(nodes)
    return cli("run", f"hydra.searchpath=[file://{Path(__file__).parent / 'configs'},file://{tmp_path / 'conf'}]",
               "pipeline=bad", "+toy_source=random", "+toy_square=square", "+toy_sum=sum",
               f"cache.root={tmp_path / 'cache'}", f"hydra.run.dir={tmp_path / 'r'}", cwd=tmp_path)


def test_bad_port_wiring(tmp_path):
    p = _pipeline_cli(tmp_path, "nodes:\n  source: {family: toy_source}\n"
                                "  square: {family: toy_square, inputs: {vector: source.vectr}}\n")
    assert p.returncode == 2
    _no_traceback(p)
    assert "node 'square' input 'vector': node 'source' has no output port 'vectr'" in p.stderr


def test_missing_input_port(tmp_path):
    p = _pipeline_cli(tmp_path, "nodes:\n  source: {family: toy_source}\n  square: {family: toy_square}\n")
    assert p.returncode == 2 and "input port 'vector' is not connected" in p.stderr
    _no_traceback(p)


def test_cycle(tmp_path):
    p = _pipeline_cli(tmp_path, "nodes:\n  a: {family: toy_square, inputs: {vector: b.vector}}\n"
                                "  b: {family: toy_square, inputs: {vector: a.vector}}\n")
    assert p.returncode == 2
    _no_traceback(p)
    assert "cycle" in p.stderr and "a" in p.stderr and "b" in p.stderr


def test_duplicate_registration(tmp_path):
    mod = tmp_path / "dup_plugins.py"
    mod.write_text(
        "from propcover.core.registry import register\nfrom propcover.core.stage import Stage\n"
        "@register\nclass Again(Stage):\n    family = 'toy_sum'\n    name = 'sum'\n")
    p = cli("plugins", cwd=tmp_path, env={"PYTHONPATH": f"{tmp_path}:{Path(__file__).parent}",
                                         "PROPCOVER_PLUGIN_MODULES": "toy_plugins,dup_plugins"})
    assert p.returncode == 2
    _no_traceback(p)
    assert "duplicate plugin toy_sum/sum" in p.stderr


def test_concurrent_runs_share_one_cache(tmp_path):
    def one(i: int):
        return cli("run", *TOY_ARGS, "toy_source.work_s=0.5",
                   f"cache.root={tmp_path / 'cache'}", f"hydra.run.dir={tmp_path / f'r{i}'}", cwd=tmp_path)

    with ThreadPoolExecutor(4) as pool:
        procs = list(pool.map(one, range(4)))
    for p in procs:
        assert p.returncode == 0, p.stderr
    docs = [json.loads((tmp_path / f"r{i}" / "run.json").read_text()) for i in range(4)]
    outs = [{n: d["nodes"][n]["outputs"] for n in d["nodes"]} for d in docs]
    assert all(o == outs[0] for o in outs)
    # each node was computed exactly once across the four runs
    for n in ("source", "square", "total"):
        assert sum(not d["nodes"][n]["hit"] for d in docs) == 1
    v = cli("cache", "verify", "--root", str(tmp_path / "cache"), cwd=tmp_path)
    assert v.returncode == 0 and "0 damaged" in v.stdout


def test_multirun_shares_cache(tmp_path):
    p = cli("run", "-m", *TOY_ARGS, "toy_square.round_to=3,4",
            "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
            f"cache.root={tmp_path / 'cache'}", f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    docs = [json.loads((tmp_path / "sweep" / str(i) / "run.json").read_text()) for i in range(2)]
    assert sum(not d["nodes"]["source"]["hit"] for d in docs) == 1  # shared stage computed once
    assert docs[0]["nodes"]["square"]["outputs"] != docs[1]["nodes"]["square"]["outputs"]


def test_cache_ls_and_gc(toy_cli, tmp_path):
    assert toy_cli().returncode == 0
    ls = cli("cache", "ls", "--root", str(tmp_path / "cache"), cwd=tmp_path)
    assert ls.returncode == 0 and "4 entries" in ls.stdout and "toy_square/square" in ls.stdout
    assert "export/toy_sum/sum" in ls.stdout  # the run folder's total.txt, kept for the next run
    assert " MB " in ls.stdout or " KB " in ls.stdout  # human-readable sizes
    gc = cli("cache", "gc", "--root", str(tmp_path / "cache"), "--max-size", "1", cwd=tmp_path)
    assert gc.returncode == 0 and "removed 4 entries" in gc.stdout
    bad = cli("cache", "gc", "--root", str(tmp_path / "cache"), "--older-than", "soon", cwd=tmp_path)
    assert bad.returncode == 2 and "error:" in bad.stderr
    _no_traceback(bad)


def test_view_without_display(toy_cli, tmp_path):
    assert toy_cli().returncode == 0
    p = cli("view", str(tmp_path / "r"), "--print-only", cwd=tmp_path)
    assert p.returncode == 0 and "run.rrd" in p.stdout
    p = cli("view", str(tmp_path / "nope"), cwd=tmp_path)
    assert p.returncode == 2 and "does not exist" in p.stderr


def test_help(tmp_path):
    p = cli("--help", cwd=tmp_path)
    assert p.returncode == 0 and "propcover run" in p.stdout


def test_table_over_runs(tmp_path):
    for i, (a, b) in enumerate([(1.0, 10), (3.0, 20)]):
        d = tmp_path / "sweep" / str(i)
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(json.dumps({"tool_path_length_m": a, "sharp_turns": b, "scene": "x"}))
        (d / "run.json").write_text(json.dumps({"status": "ok"}))
    bad = tmp_path / "sweep" / "2"
    bad.mkdir()
    (bad / "metrics.json").write_text(json.dumps({"tool_path_length_m": 100.0}))
    (bad / "run.json").write_text(json.dumps({"status": "failed"}))
    p = cli("table", str(tmp_path / "sweep"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "| tool_path_length_m | 2 ± 1.4 | 2 |" in p.stdout
    assert (tmp_path / "sweep" / "table.csv").read_text().count("\n") == 3


def test_multirun_with_a_failing_job_fails(tmp_path):
    p = cli("run", "-m", *TOY_ARGS, "toy_source.n=10,-1", "hydra/launcher=joblib",
            f"cache.root={tmp_path / 'cache'}", f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert p.returncode == 2
    _no_traceback(p)
    assert "toy_source.n = -1 is out of range" in p.stderr and "1 job(s) of the sweep failed" in p.stderr
    assert json.loads((tmp_path / "sweep" / "1" / "run.json").read_text())["status"] == "failed"
    assert not (tmp_path / "sweep" / "1" / "run.rrd").exists()


def test_version(tmp_path):
    p = cli("--version", cwd=tmp_path)
    assert p.returncode == 0 and p.stdout.startswith("propcover "), p.stdout + p.stderr


def test_stage_lines_say_cached_or_computed(toy_cli, tmp_path):
    first = toy_cli()
    assert "computed source" in first.stderr + first.stdout and "(new)" in first.stderr + first.stdout
    again = toy_cli("toy_square.round_to=3")
    out = again.stderr + again.stdout
    assert "cached   source" in out and "(params changed: round_to)" in out, out
