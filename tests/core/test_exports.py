"""Cached exports (core/exports.py): a warm run writes the stored files instead of exporting again."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from toy_plugins import ToySum

from propcover.core.cache import Cache
from propcover.core.dag import build_pipeline
from propcover.core.exports import ExportedFiles, export_key
from propcover.core.runner import Runner

SPEC = {"nodes": {
    "source": {"family": "toy_source"},
    "square": {"family": "toy_square", "inputs": {"vector": "source.vector"}},
    "total": {"family": "toy_sum", "inputs": {"vector": "square.vector"}},
}}


def cfg(seed: int = 0) -> dict:
    return {"toy_source": {"plugin": "random", "n": 5_000, "seed": seed},
            "toy_square": {"plugin": "square"}, "toy_sum": {"plugin": "sum"}}


@pytest.fixture
def calls(monkeypatch):
    """How often ToySum.export ran."""
    n = {"export": 0}
    real = ToySum.export

    def counted(self, outputs, folder):
        n["export"] += 1
        return real(self, outputs, folder)

    monkeypatch.setattr(ToySum, "export", counted)
    return n


def run(tmp: Path, run_dir: str, seed: int = 0):
    pipe = build_pipeline(SPEC, cfg(seed))
    return Runner(pipe, Cache(tmp / "cache"), run_dir=tmp / run_dir, record=False).run()


def export_entries(tmp: Path) -> list[str]:
    cache = Cache(tmp / "cache")
    return sorted(k for k in cache.keys() if cache.info(k).node.endswith(":export"))


def test_warm_run_writes_the_cached_files_without_exporting(tmp_path, calls):
    first = run(tmp_path, "a")
    assert calls["export"] == 1 and first.exports == ["total.txt"]
    second = run(tmp_path, "b")
    assert calls["export"] == 1, "the warm run exported again"
    assert second.exports == first.exports
    assert (tmp_path / "b" / "total.txt").read_bytes() == (tmp_path / "a" / "total.txt").read_bytes()
    assert len(export_entries(tmp_path)) == 1


def test_other_outputs_export_again(tmp_path, calls):
    run(tmp_path, "a", seed=0)
    run(tmp_path, "b", seed=1)
    assert calls["export"] == 2
    assert (tmp_path / "a" / "total.txt").read_text() != (tmp_path / "b" / "total.txt").read_text()
    assert len(export_entries(tmp_path)) == 2


def test_damaged_export_entry_is_exported_again(tmp_path, calls):
    run(tmp_path, "a")
    cache = Cache(tmp_path / "cache")
    (key,) = export_entries(tmp_path)
    npz = cache.entry_dir(key) / "files.npz"
    npz.write_bytes(npz.read_bytes()[:-7])
    run(tmp_path, "b")
    assert calls["export"] == 2
    assert (tmp_path / "b" / "total.txt").read_bytes() == (tmp_path / "a" / "total.txt").read_bytes()
    assert cache.check(key) is None  # replaced by the fresh export
    shutil.rmtree(cache.entry_dir(key))
    run(tmp_path, "c")
    assert calls["export"] == 3


def test_key_covers_non_semantic_params_and_export_inputs(monkeypatch):
    from toy_plugins import ToySource

    a, b = ToySource(), ToySource()
    b.params.workers = 7  # not in the node's key: a different file could still follow from it
    digests = {"vector": "0" * 64}
    assert export_key(a, digests, {})[0] != export_key(b, digests, {})[0]
    assert export_key(a, digests, {})[0] == export_key(ToySource(), digests, {})[0]
    assert export_key(a, digests, {"start_time_ns": 1})[0] != export_key(a, digests, {"start_time_ns": 2})[0]
    assert export_key(a, digests, {})[0] != export_key(a, {"vector": "1" * 64}, {})[0]


def test_exported_files_round_trip(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "a.bin").write_bytes(bytes(range(256)) * 3)
    (tmp_path / "empty.txt").write_bytes(b"")
    files = ExportedFiles.read(tmp_path, ["x/a.bin", "empty.txt"])
    assert [b.dtype for b in files.blobs] == [np.uint8, np.uint8]
    out = tmp_path / "copy"
    assert files.write(out) == ["x/a.bin", "empty.txt"]
    assert (out / "x" / "a.bin").read_bytes() == (tmp_path / "x" / "a.bin").read_bytes()
    assert (out / "empty.txt").read_bytes() == b""


def test_playback_bag_depends_on_the_run_start(tmp_path):
    from propcover.plugins.playback.default import DefaultPlayback, PlaybackParams

    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "config.yaml").write_text("x: 1\n")
    st = DefaultPlayback()
    assert st.start_ns(tmp_path) == (tmp_path / ".hydra" / "config.yaml").stat().st_mtime_ns
    assert st.export_inputs(tmp_path) is None  # stamped with this run's start: never cached
    fixed = DefaultPlayback(PlaybackParams(start_time="2024-06-01T12:00:00Z"))
    assert fixed.export_inputs(tmp_path) == {"start_time_ns": 1_717_243_200_000_000_000}


def test_a_run_dependent_export_is_written_and_not_cached(tmp_path, calls, monkeypatch):
    monkeypatch.setattr(ToySum, "export_inputs", lambda self, folder: None)
    run(tmp_path, "a")
    run(tmp_path, "b")
    assert calls["export"] == 2 and export_entries(tmp_path) == []
    assert (tmp_path / "b" / "total.txt").read_bytes() == (tmp_path / "a" / "total.txt").read_bytes()
