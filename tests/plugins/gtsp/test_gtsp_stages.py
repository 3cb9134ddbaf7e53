"""Stage contracts of gtsp/lkh_noon_bean and gtsp/glns, their configs, and the CLI."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from gtsp_cases import random_instance

from propcover.core.params import build_params
from propcover.core.registry import REGISTRY
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.gtsp import check_tour, write_gtsp
from propcover.plugins.gtsp.artifacts import GTSPTour
from propcover.plugins.gtsp.cli import _standalone, add_parser, main
from propcover.plugins.gtsp.stages import GLNS, LKHNoonBean

CONFIGS = Path(__file__).resolve().parents[3] / "configs" / "gtsp"


class TestLKHNoonBeanContract(StageContract):
    stage_cls = LKHNoonBean
    params = {"seed": 2, "runs": 1}

    def make_inputs(self):
        return {"instance": random_instance(1, 7)}


class TestGLNSContract(StageContract):
    stage_cls = GLNS
    params = {"seed": 3}

    def make_inputs(self):
        return {"instance": random_instance(2, 7, open_path=True)}


@pytest.mark.parametrize("name", ["lkh_noon_bean", "glns"])
def test_registered_and_config_matches_params(name):
    cls = REGISTRY.get("gtsp", name)
    cfg = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    assert cfg.pop("plugin") == name
    p = build_params(cls.Params, cfg, f"gtsp/{name}")
    assert p == cls.Params()  # the shipped config is the defaults, every key known


def test_stage_output_is_a_valid_tour(tmp_path):
    inst = random_instance(5, 9, max_size=4)
    out = run_stage(GLNS, {"seed": 1}, {"instance": inst})
    tour = out["tour"]
    assert isinstance(tour, GTSPTour) and check_tour(inst, tour.nodes) == []
    files = GLNS().export(out, tmp_path)
    assert json.loads(files[0].read_text())["nodes"] == tour.nodes.tolist()


@pytest.fixture()
def gtsp_file(tmp_path):
    return write_gtsp(random_instance(6, 8), tmp_path / "r.gtsp")


def _parse(argv):
    ap = argparse.ArgumentParser(prog="propcover")
    add_parser(ap.add_subparsers(dest="command"))
    return ap.parse_args(argv)


def test_cli_json(gtsp_file, capsys):
    args = _parse(["gtsp", "solve", str(gtsp_file), "--backend", "glns", "--seed", "4", "--time-limit", "5",
                   "--json"])
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"cost", "tour", "seconds"}
    assert sorted(out["tour"]) == sorted(set(out["tour"])) and min(out["tour"]) >= 1  # 1-based ids
    from propcover.plugins.gtsp import read_gtsp, tour_cost

    inst = read_gtsp(gtsp_file)
    nodes = np.array(out["tour"]) - 1
    assert check_tour(inst, nodes) == []
    assert out["cost"] == pytest.approx(tour_cost(inst, nodes))


def test_cli_text_and_errors(gtsp_file, tmp_path, capsys):
    assert _standalone(["solve", str(gtsp_file)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("cost: ") and "\ntour: " in text and "\nseconds: " in text
    bad = tmp_path / "bad.gtsp"
    bad.write_text(gtsp_file.read_text().replace("EOF\n", ""))
    assert _standalone(["solve", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "missing EOF" in err and "bad.gtsp:" in err


def test_python_dash_m(gtsp_file):
    r = subprocess.run([sys.executable, "-m", "propcover.plugins.gtsp.cli", "solve", str(gtsp_file), "--json",
                        "--backend", "glns", "--time-limit", "3"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["cost"] > 0


def test_glns_safety_time_fails_the_node_instead_of_returning_a_timed_tour():
    """The iteration budgets decide the tour; the safety time only fails loudly (and is not in the key)."""
    from propcover.core.errors import SafetyTimeExceeded
    from propcover.core.params import semantic_params

    inst = random_instance(6, 40, max_size=4)
    with pytest.raises(SafetyTimeExceeded, match="GLNS on 40 sets.*safety time of 1e-09 s.*gtsp.safety_time_s"):
        run_stage(GLNS, {"seed": 1, "safety_time_s": 1e-9}, {"instance": inst})
    a = run_stage(GLNS, {"seed": 1, "max_iterations": 300, "safety_time_s": 600.0}, {"instance": inst})["tour"]
    b = run_stage(GLNS, {"seed": 1, "max_iterations": 300, "safety_time_s": None}, {"instance": inst})["tour"]
    assert np.array_equal(a.nodes, b.nodes)
    assert "safety_time_s" not in semantic_params(GLNS.Params(safety_time_s=5.0))
    assert "safety_time_s" not in semantic_params(LKHNoonBean.Params(safety_time_s=5.0))


def test_lkh_safety_time_fails_loudly_when_lkh_may_have_been_cut_short(monkeypatch):
    """An LKH pass that used the safety time of CPU raises; one under it gives the tour of no limit."""
    import time

    from propcover.core.errors import SafetyTimeExceeded

    inst = random_instance(7, 12)
    free = run_stage(LKHNoonBean, {"seed": 2, "runs": 1}, {"instance": inst})["tour"]
    limited = run_stage(LKHNoonBean, {"seed": 2, "runs": 1, "safety_time_s": 600.0}, {"instance": inst})["tour"]
    assert np.array_equal(free.nodes, limited.nodes)
    ticks = iter(range(0, 10**6, 1000))  # every process_time() call: 1000 s of CPU later
    monkeypatch.setattr(time, "process_time", lambda: float(next(ticks)))
    with pytest.raises(SafetyTimeExceeded, match="LKH on the .*safety time of 600 s"):
        run_stage(LKHNoonBean, {"seed": 2, "runs": 1, "safety_time_s": 600.0}, {"instance": inst})


def test_a_solve_is_a_cache_item_that_a_later_node_with_the_same_solver_reuses(tmp_path, monkeypatch):
    """The lazy lift-off loop of hl_graph / ll_graph solves with the guide's / tour's solver; the guide and
    tour nodes then find the last round's tour instead of solving the same instance again."""
    from propcover.core.cache import Cache
    from propcover.core.executors import SerialExecutor
    from propcover.core.progress import quiet
    from propcover.core.stage import StageContext
    from propcover.plugins.gtsp import stages

    calls = []
    real = stages.solve_with_stats
    monkeypatch.setattr(stages, "solve_with_stats", lambda *a, **k: calls.append(1) or real(*a, **k))
    ctx = StageContext(node="guide", executor=SerialExecutor(), progress=quiet(), cache=Cache(tmp_path))
    inst = random_instance(4, 6)
    stage = LKHNoonBean(build_params(LKHNoonBean.Params, {"runs": 1}, "gtsp"))
    first, _ = stage.solve(inst, ctx)
    again, msg = stage.solve(inst, ctx)
    assert len(calls) == 1 and "reused" in msg
    assert np.array_equal(first.nodes, again.nodes) and first.cost == again.cost
    other = LKHNoonBean(build_params(LKHNoonBean.Params, {"runs": 1, "seed": 9}, "gtsp"))
    other.solve(inst, ctx)  # other params: another item
    LKHNoonBean(build_params(LKHNoonBean.Params, {"runs": 1, "safety_time_s": 5.0}, "gtsp")).solve(inst, ctx)
    assert len(calls) == 2  # a non-semantic param does not make a new item
