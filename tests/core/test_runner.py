"""Runner + cache behaviour on the toy pipeline (in-process, real cache on disk)."""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from propcover.core.cache import Cache
from propcover.core.dag import build_pipeline
from propcover.core.executors import ProcessExecutor, SerialExecutor
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.runner import Runner
from propcover.core.stage import Stage

SPEC = {"nodes": {
    "source": {"family": "toy_source"},
    "square": {"family": "toy_square", "inputs": {"vector": "source.vector"}},
    "total": {"family": "toy_sum", "inputs": {"vector": "square.vector"}},
}}


def cfg(**over):
    c = {"toy_source": {"plugin": "random", "n": 50_000, "seed": 0, "work_s": 0.0},
         "toy_square": {"plugin": "square", "work_s": 0.0, "round_to": 6},
         "toy_sum": {"plugin": "sum", "work_s": 0.0}}
    for k, v in over.items():
        fam, p = k.split("__")
        c[fam][p] = v
    return c


def run(tmp_path: Path, run_dir: str | None = None, executor=None, until=None, **over):
    pipe = build_pipeline(SPEC, cfg(**over))
    r = Runner(pipe, Cache(tmp_path / "cache"), executor=executor,
               run_dir=(tmp_path / run_dir) if run_dir else None, record=run_dir is not None)
    return r.run(until=until)


def test_second_run_all_hits_and_10x_faster(tmp_path):
    slow = dict(toy_source__work_s=1.0, toy_square__work_s=1.0, toy_sum__work_s=1.0)
    t0 = time.perf_counter()
    first = run(tmp_path, **slow)
    t1 = time.perf_counter()
    second = run(tmp_path, **slow)
    t2 = time.perf_counter()
    assert not any(r.hit for r in first.nodes.values())
    assert all(r.hit for r in second.nodes.values())
    assert (t1 - t0) >= 10 * (t2 - t1), (t1 - t0, t2 - t1)
    assert {n: r.outputs for n, r in first.nodes.items()} == {n: r.outputs for n, r in second.nodes.items()}


def test_param_change_reruns_node_and_dependants_only(tmp_path):
    run(tmp_path)
    res = run(tmp_path, toy_square__round_to=3)
    assert res.nodes["source"].hit
    assert not res.nodes["square"].hit and res.nodes["square"].reason == "params: round_to"
    assert not res.nodes["total"].hit and res.nodes["total"].reason == "input: vector"


def test_identical_output_stops_invalidation(tmp_path):
    run(tmp_path)
    res = run(tmp_path, toy_square__work_s=0.01)  # semantic param, same output
    assert not res.nodes["square"].hit and res.nodes["square"].reason == "params: work_s"
    assert res.nodes["total"].hit


def test_code_change_is_a_reason(tmp_path):
    from propcover.core.runner import miss_reason

    old = {"stage": "a/b", "version": "1", "code": "x", "params": {}, "inputs": {}}
    assert miss_reason(old, dict(old, code="y")) == "code"
    assert miss_reason(old, dict(old, version="2")) == "version"
    assert miss_reason(None, old) == "missing"


def test_corrupt_artifact_is_recomputed_with_warning(tmp_path):
    first = run(tmp_path)
    cache = Cache(tmp_path / "cache")
    key = first.nodes["square"].key
    f = cache.entry_dir(key) / "vector.npz"
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    res = run(tmp_path)
    assert [m for m in res.nodes["square"].messages if m.startswith("warning:")] == [
        f"warning: cache entry of node 'square' is damaged and is recomputed: {f}: file hash does not match "
        "the manifest"]
    assert not res.nodes["square"].hit and res.nodes["square"].reason == "corrupt"
    assert res.nodes["total"].hit  # recomputed output is identical
    assert res.nodes["square"].outputs == first.nodes["square"].outputs
    assert cache.verify() == []


def test_truncated_entry_is_recomputed(tmp_path):
    first = run(tmp_path)
    cache = Cache(tmp_path / "cache")
    f = cache.entry_dir(first.nodes["source"].key) / "vector.npz"
    f.write_bytes(f.read_bytes()[:100])
    assert cache.verify() and cache.verify()[0][0] == first.nodes["source"].key
    res = run(tmp_path)
    assert res.nodes["source"].reason == "corrupt"
    assert cache.verify() == []


def test_until_runs_only_what_is_needed(tmp_path):
    res = run(tmp_path, until="square")
    assert set(res.nodes) == {"source", "square"}


def test_results_identical_for_1_and_2_workers(tmp_path):
    a = run(tmp_path / "a", executor=SerialExecutor())
    b = run(tmp_path / "b", executor=ProcessExecutor(2))
    assert {n: r.outputs for n, r in a.nodes.items()} == {n: r.outputs for n, r in b.nodes.items()}
    assert a.nodes["square"].key == b.nodes["square"].key


def test_same_config_twice_same_digests_fresh_caches(tmp_path):
    a = run(tmp_path / "a")
    b = run(tmp_path / "b")
    assert {n: r.outputs for n, r in a.nodes.items()} == {n: r.outputs for n, r in b.nodes.items()}


def test_run_json_and_exports(tmp_path):
    res = run(tmp_path, run_dir="run1")
    doc = json.loads((tmp_path / "run1" / "run.json").read_text())
    assert doc["schema"] == 1 and doc["status"] == "ok"
    for name, node in doc["nodes"].items():
        assert set(node) >= {"key", "hit", "reason", "seconds", "outputs"}
        assert node["outputs"] == res.nodes[name].outputs
    assert (tmp_path / "run1" / "total.txt").exists()
    rrd = tmp_path / "run1" / "run.rrd"
    assert rrd.exists() and rrd.stat().st_size > 0
    # hits are logged and exported too
    run(tmp_path, run_dir="run2")
    assert (tmp_path / "run2" / "total.txt").read_text() == (tmp_path / "run1" / "total.txt").read_text()
    assert (tmp_path / "run2" / "run.rrd").stat().st_size > 0


def test_gc_keeps_entries_in_use(tmp_path):
    run(tmp_path)
    cache = Cache(tmp_path / "cache")
    keys = cache.keys()
    assert len(keys) == 3
    holder = Cache(tmp_path / "cache")
    holder.hold_in_use(keys[0])  # another "process" (own file descriptor) is using it
    res = cache.gc(max_bytes=1)
    assert keys[0] not in res.removed and set(res.removed) == set(keys[1:]) and res.in_use == [keys[0]]
    holder.release_all()
    assert cache.gc(max_bytes=1).removed == [keys[0]]
    assert cache.keys() == []


def test_gc_by_size_removes_least_recently_used(tmp_path):
    run(tmp_path)
    cache = Cache(tmp_path / "cache")
    sizes = {k: cache.info(k).size_bytes for k in cache.keys()}
    removed = cache.gc(max_bytes=sum(sizes.values()) - 1).removed
    assert len(removed) >= 1
    assert sum(sizes[k] for k in cache.keys()) <= sum(sizes.values()) - 1


def test_input_file_content_is_in_the_key(tmp_path):
    from dataclasses import dataclass

    from propcover.core.params import param
    from propcover.core.registry import REGISTRY, register
    from propcover.core.stage import Stage
    from toy_plugins import Vector

    @dataclass
    class P:
        path: str = param("")

    @register
    class ReadFile(Stage):
        family = "toy_file"
        name = "read"
        Params = P
        outputs = {"vector": Vector}

        def input_files(self):
            return [Path(self.params.path)]

        def run(self, inputs, ctx):
            return {"vector": Vector(np.frombuffer(Path(self.params.path).read_bytes(), dtype=np.uint8).copy(), "f")}

    try:
        f = tmp_path / "data.bin"
        f.write_bytes(b"abc")
        spec = {"nodes": {"read": {"family": "toy_file"}}}
        c = {"toy_file": {"plugin": "read", "path": str(f)}}
        cache = Cache(tmp_path / "cache")
        assert not Runner(build_pipeline(spec, c), cache).run().nodes["read"].hit
        assert Runner(build_pipeline(spec, c), cache).run().nodes["read"].hit
        f.write_bytes(b"abd")  # same path, new content
        res = Runner(build_pipeline(spec, c), cache).run()
        assert not res.nodes["read"].hit and res.nodes["read"].reason.startswith("input: file:")
    finally:
        REGISTRY.unregister("toy_file", "read")


def test_a_crashing_stage_marks_the_run_failed(tmp_path):
    from propcover.core.registry import REGISTRY, register
    from propcover.core.stage import Stage
    from toy_plugins import Vector

    @register
    class Crash(Stage):
        family = "toy_crash"
        name = "crash"
        outputs = {"vector": Vector}

        def run(self, inputs, ctx):
            raise RuntimeError("a bug, not a user error")

    try:
        pipe = build_pipeline({"nodes": {"c": {"family": "toy_crash"}}}, {"toy_crash": {"plugin": "crash"}})
        with pytest.raises(RuntimeError):
            Runner(pipe, Cache(tmp_path / "cache"), run_dir=tmp_path / "run").run()
        doc = json.loads((tmp_path / "run" / "run.json").read_text())
        assert doc["status"] == "failed" and "a bug" in doc["error"]
        assert not (tmp_path / "run" / "run.rrd").exists()
        assert Cache(tmp_path / "cache").keys() == []
    finally:
        REGISTRY.unregister("toy_crash", "crash")


def test_the_validation_pass_runs_before_any_node_and_caches_nothing(tmp_path):
    """Issue #20: a bad file of a downstream node used to fail after its upstream was cached."""
    from dataclasses import dataclass

    from propcover.core.errors import InputError
    from propcover.core.params import param
    from propcover.core.registry import REGISTRY, register
    from propcover.core.stage import Stage
    from toy_plugins import Vector

    calls: list[str] = []

    @dataclass
    class P:
        path: str = param("")

    @register
    class Reader(Stage):
        family = "toy_reader"
        name = "read"
        Params = P
        inputs = {"vector": Vector}
        outputs = {"vector": Vector}

        def validate(self):
            calls.append("validate")
            if not Path(self.params.path).is_file():
                raise InputError(f"{self.params.path}: file not found")

        def run(self, inputs, ctx):
            return {"vector": inputs["vector"]}

    try:
        spec = {"nodes": {**SPEC["nodes"], "reader": {"family": "toy_reader", "inputs": {"vector": "total.total"}}}}
        bad = dict(cfg(), toy_reader={"plugin": "read", "path": str(tmp_path / "missing.bin")})
        with pytest.raises(InputError, match=r"^reader \(toy_reader/read\): .*missing\.bin: file not found$"):
            Runner(build_pipeline(spec, bad), Cache(tmp_path / "cache"), run_dir=tmp_path / "run").run()
        assert calls == ["validate"] and Cache(tmp_path / "cache").keys() == []  # not even the source node
        doc = json.loads((tmp_path / "run" / "run.json").read_text())
        assert doc["status"] == "failed" and doc["nodes"] == {} and "file not found" in doc["error"]
        (tmp_path / "data.bin").write_bytes(b"x")
        good = dict(cfg(), toy_reader={"plugin": "read", "path": str(tmp_path / "data.bin")})
        assert Runner(build_pipeline(spec, good), Cache(tmp_path / "cache")).run().status == "ok"
    finally:
        REGISTRY.unregister("toy_reader", "read")


def test_a_cached_source_node_is_not_validated_again(tmp_path):
    from propcover.core.registry import REGISTRY, register
    from toy_plugins import ToySource

    calls: list[int] = []

    @register
    class CountingSource(ToySource):
        family = "toy_counting"
        name = "random"

        def validate(self):
            calls.append(1)

    try:
        spec = {"nodes": {"source": {"family": "toy_counting"}}}
        c = {"toy_counting": {"plugin": "random", "n": 10}}
        first = Runner(build_pipeline(spec, c), Cache(tmp_path / "cache")).run()
        assert calls == [1] and not first.nodes["source"].hit
        again = Runner(build_pipeline(spec, c), Cache(tmp_path / "cache")).run()
        assert calls == [1] and again.nodes["source"].hit  # its key covers params and files
        Cache(tmp_path / "cache").delete(first.nodes["source"].key)
        Runner(build_pipeline(spec, c), Cache(tmp_path / "cache")).run()
        assert calls == [1, 1]
    finally:
        REGISTRY.unregister("toy_counting", "random")


# --- the runner hands its timings to the stages' finish ----------------------------------
@dataclass
class _P:
    n: int = param(3, ge=1, help="length")


@register
class ToyMetrics(Stage):
    family = "toy_metrics"
    name = "fixed"
    Params = _P
    inputs: dict = {}
    outputs: dict = {}

    def run(self, inputs, ctx):
        return {}

    def export(self, outputs, folder):
        p = Path(folder) / "metrics.json"
        p.write_text(json.dumps({"sharp_turns": self.params.n, "verified": True}))
        return [p]

    def finish(self, outputs, folder, run):
        p = Path(folder) / "metrics.json"
        doc = dict(json.loads(p.read_text()), computation_time_s=run.computation_time_s, wall_time_s=run.wall_time_s)
        p.write_text(json.dumps(doc))
        return f"toy metrics: {doc['sharp_turns']}"


def test_the_runner_hands_its_timings_to_finish_and_keeps_the_summaries(tmp_path):
    pipe = build_pipeline({"nodes": {"m": {"family": "toy_metrics"}}}, {"toy_metrics": {"plugin": "fixed"}})
    res = Runner(pipe, Cache(tmp_path / "cache"), run_dir=tmp_path / "run", record=False).run()
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert m["sharp_turns"] == 3 and m["verified"] is True
    assert m["wall_time_s"] == pytest.approx(run["seconds"]) == pytest.approx(res.seconds)
    assert m["computation_time_s"] == pytest.approx(sum(n["seconds"] for n in run["nodes"].values()))
    assert res.summaries == ["toy metrics: 3"]


def test_two_nodes_writing_one_file_is_refused(tmp_path, monkeypatch):
    """One writer per file name: a second node exporting the same path is a plugin bug, named."""
    from toy_plugins import ToySquare

    def export(self, outputs, folder):
        p = folder / "total.txt"
        p.write_text("square\n")
        return [p]

    monkeypatch.setattr(ToySquare, "export", export)
    with pytest.raises(RuntimeError, match=r"total.txt is written by node 'square' and again by node 'total'"):
        run(tmp_path, run_dir="run")


def test_run_files_get_the_mode_of_a_plain_write(tmp_path):
    """run.json is written atomically (mkstemp makes 0600); it must be as readable as the other files."""
    import os

    run(tmp_path, run_dir="run")
    mask = os.umask(0)
    os.umask(mask)
    for f in ("run.json", "total.txt"):
        assert (tmp_path / "run" / f).stat().st_mode & 0o777 == 0o666 & ~mask, f


def test_stage_lines_say_cached_or_computed_and_why():
    from propcover.core.runner import describe_miss

    assert describe_miss("missing") == "new"
    assert describe_miss("params: round_to, work_s") == "params changed: round_to, work_s"
    assert describe_miss("input: vector") == "inputs changed: vector"
    assert describe_miss("code") == "code changed" and describe_miss("corrupt") == "cache entry damaged"


def test_a_long_stage_prints_a_heartbeat_when_not_on_a_terminal():
    import io

    from rich.console import Console

    from propcover.core.progress import Progress

    out = io.StringIO()
    prog = Progress(console=Console(file=out, force_terminal=False, width=200), heartbeat_s=0.05)
    with prog, prog.stage("hl_graph"):
        for _ in prog.track(range(3), desc="HL lift-off paths"):
            time.sleep(0.12)
    text = out.getvalue()
    assert "hl_graph still running" in text and "HL lift-off paths" in text and "/3" in text
    assert " s left" in text  # after the first item, the time left at its rate
    quiet_out = io.StringIO()
    prog = Progress(console=Console(file=quiet_out, force_terminal=True, width=200), heartbeat_s=0.05)
    with prog, prog.stage("hl_graph"):
        time.sleep(0.12)
    assert "still running" not in quiet_out.getvalue()  # a terminal shows bars instead
