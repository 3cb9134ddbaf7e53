"""Run a validated pipeline: cache lookups, stage execution, checks, logs, exports, run.json.

Before anything is computed, a validation pass calls every node's ``Stage.validate`` (the
checks of params and the files they name, e.g. mesh validity and URDF frames): bad input
stops the run there, with nothing computed or cached. A node without inputs whose entry is
already cached is not validated again (its files passed when it was computed).

Then, for each node in topological order, the runner computes the cache key from the stage's
identity, source digest, semantic params and the *content digests* of its inputs; a
verified cache entry is a hit, anything else runs the stage and stores its outputs. Only
when every node has succeeded and passed its ``check`` are the rerun recording and the
user-facing exports written, so a failed run leaves nothing that looks like a result.

``run.json`` (schema 1)::

    {"schema": 1, "status": "ok" | "failed" | "interrupted", "error": str | null,
     "signal": null | "SIGINT" | "SIGTERM", "seconds": float,
     "cache_root": str, "until": str | null, "order": [node, ...], "missing": {node: why},
     "nodes": {node: {"plugin": "family/name", "key": sha256, "hit": bool,
                      "reason": "hit" | "missing" | "corrupt" | "code" | "params: a, b" |
                                "input: port" | "stage" | "version",
                      "seconds": float, "outputs": {port: digest}, "messages": [str],
                      "memory_mb": {"main": MiB, "workers": MiB}}},
     "exports": [relative paths]}

After a successful run the runner calls every node's ``Stage.finish`` with the two run-level
timings only it knows (``RunTimes``: ``computation_time_s`` = Σ of the nodes' ``seconds`` in
run.json, a cache hit counting the seconds of its lookup, and ``wall_time_s`` = run.json's
``seconds``); a stage may add them to its exports (the verifier's metrics.json) and return a
summary, which ``RunResult.summaries`` hands to the CLI.
"""
from __future__ import annotations

import hashlib
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from propcover.core.artifacts import CorruptArtifact, atomic_write_bytes
from propcover.core.cache import Cache
from propcover.core.dag import Node, Pipeline
from propcover.core.errors import PropcoverError, VerificationError
from propcover.core.executors import Executor, SerialExecutor
from propcover.core.exports import restore_or_export
from propcover.core.hashing import CodeMemo, cache_key, key_document, source_digest, use_code_memo
from propcover.core.memory import PeakMemory
from propcover.core.progress import Progress, quiet
from propcover.core.stage import RunTimes, StageContext

RUN_SCHEMA = 1
CODE_MEMO_FILE = "code_memo.json"  # under the cache root: see hashing.CodeMemo
log = logging.getLogger("propcover")


@dataclass
class NodeRecord:
    plugin: str
    key: str
    hit: bool
    reason: str
    seconds: float
    outputs: dict[str, str]
    messages: list[str] = field(default_factory=list)
    #: peak resident memory during the node [MiB]: this process and the sum of the workers'
    #: (``core/memory.py``; None where /proc is missing)
    memory_mb: dict[str, float | None] = field(default_factory=dict)


@dataclass
class RunResult:
    """What a run produced: per-node records and the output values (in memory)."""

    status: str
    nodes: dict[str, NodeRecord]
    values: dict[str, dict[str, Any]]
    run_dir: Path | None
    seconds: float
    error: str | None = None
    exports: list[str] = field(default_factory=list)
    signal: str | None = None  # "SIGINT" | "SIGTERM" when status is "interrupted"
    summaries: list[str] = field(default_factory=list)  # the stages' ``finish`` texts (successful runs)


def file_digests(paths: list[Path]) -> dict[str, str]:
    """``{"file:<path>": sha256 of its bytes}``; an unreadable file hashes as "unreadable"
    (the stage itself then reports it)."""
    out = {}
    for p in paths:
        try:
            out[f"file:{Path(p).expanduser().resolve()}"] = hashlib.sha256(Path(p).expanduser().read_bytes()).hexdigest()
        except OSError:
            out[f"file:{Path(p).expanduser().resolve()}"] = "unreadable"
    return out


def miss_reason(old: dict[str, Any] | None, new: dict[str, Any]) -> str:
    """Say what changed between the last key document of a node and the current one."""
    if old is None:
        return "missing"
    if old.get("stage") != new["stage"]:
        return "stage"
    if old.get("version") != new["version"]:
        return "version"
    if old.get("code") != new["code"]:
        return "code"
    if old.get("params") != new["params"]:
        a, b = old.get("params") or {}, new["params"]
        changed = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        return "params: " + ", ".join(changed)
    if old.get("inputs") != new["inputs"]:
        a, b = old.get("inputs") or {}, new["inputs"]
        changed = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
        return "input: " + ", ".join(changed)
    return "missing"


def describe_miss(reason: str) -> str:
    """The terminal's words for a node that was computed (``reason`` as run.json has it)."""
    if reason == "missing":
        return "new"
    if reason == "corrupt":
        return "cache entry damaged"
    if reason in ("stage", "version", "code"):
        return {"stage": "plugin changed", "version": "stage version changed", "code": "code changed"}[reason]
    for prefix, words in (("params: ", "params changed: "), ("input: ", "inputs changed: ")):
        if reason.startswith(prefix):
            return words + reason[len(prefix):]
    return reason


class Runner:
    """Executes a :class:`Pipeline` against a :class:`Cache`."""

    def __init__(self, pipeline: Pipeline, cache: Cache, executor: Executor | None = None,
                 progress: Progress | None = None, run_dir: Path | None = None,
                 record: bool = True, run_name: str = "propcover") -> None:
        self.pipeline = pipeline
        self.cache = cache
        self.executor = executor or SerialExecutor()
        self.progress = progress or quiet()
        self.run_dir = Path(run_dir) if run_dir is not None else None
        self.record = record
        self.run_name = run_name

    # ------------------------------------------------------------------------------
    def run(self, until: str | None = None) -> RunResult:
        t0 = time.perf_counter()
        order = self.pipeline.upstream_closure(until) if until else list(self.pipeline.order)
        values: dict[str, dict[str, Any]] = {}
        digests: dict[str, dict[str, str]] = {}
        records: dict[str, NodeRecord] = {}
        status, error, exports, signal_name = "ok", None, [], None
        memo = CodeMemo(self.cache.root / CODE_MEMO_FILE)  # the code digests of the keys, unparsed
        use_code_memo(memo)
        try:
            self.validate(order)
            with self.progress:
                for name in order:
                    node = self.pipeline.nodes[name]
                    with self.progress.stage(name):
                        rec = self._run_node(node, values, digests)
                    records[name] = rec
                    flag = "cached  " if rec.hit else "computed"
                    why = "" if rec.hit else f"  ({describe_miss(rec.reason)})"
                    self.progress.print(f"{flag} {name:<14} {rec.plugin:<32} {rec.seconds:8.2f} s{why}")
                try:
                    for name in order:
                        node = self.pipeline.nodes[name]
                        node.stage_cls(node.params).check(values[name])
                except VerificationError:
                    if self.run_dir is not None and self.record:
                        # For inspection only: a recording under debug/, no exports.
                        self._log_and_export(order, values, digests, rrd=self.run_dir / "debug" / "failed_run.rrd",
                                             export=False)
                        self.progress.print(f"the failed run's stage outputs are in {self.run_dir / 'debug'} "
                                            "(for debugging; not a result)")
                    raise
                if self.run_dir is not None:
                    exports = self._log_and_export(order, values, digests, rrd=self.run_dir / "run.rrd")
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM turned into Interrupted by the CLI
            status, signal_name = "interrupted", getattr(exc, "signal_name", "SIGINT")
            raise
        except BaseException as exc:  # user errors and bugs alike: the run is not a result
            status, error = "failed", str(exc) or type(exc).__name__
            raise
        finally:
            use_code_memo(None)
            if self.cache.root.is_dir():  # the memo never creates a cache (a run refused at validation writes nothing)
                memo.save()
            self.cache.release_all()
            self.executor.close(terminate=status == "interrupted")
            result = RunResult(status, records, values, self.run_dir, time.perf_counter() - t0, error, exports,
                               signal_name)
            if self.run_dir is not None:
                self._write_run_json(result, until)
                if status == "ok":
                    result.summaries = self._finish(result)
        return result

    def validate(self, order: list[str]) -> None:
        """The validation pass: every node's ``Stage.validate`` before any node is computed.

        A node without inputs whose cache entry exists is skipped: its key covers its params
        and its files' bytes, and the same checks passed when the entry was computed.
        """
        for name in order:
            node = self.pipeline.nodes[name]
            stage = node.stage_cls(node.params)
            if not node.inputs:
                key, _ = self._key(node, stage, {})
                try:
                    if self.cache.read_manifest(key) is not None:
                        continue
                except CorruptArtifact:
                    pass  # damaged: validate, then the node is recomputed
            try:
                stage.validate()
            except PropcoverError as exc:
                raise type(exc)(f"{node.name} ({node.plugin}): {exc}") from exc

    @staticmethod
    def _key(node: Node, stage: Any, input_digests: dict[str, str]) -> tuple[str, dict[str, Any]]:
        """The node's cache key and key document (see ``core/hashing.py``)."""
        cls = node.stage_cls
        digests = dict(input_digests)
        digests.update(file_digests(stage.input_files()))
        kw = dict(family=cls.family, name=cls.name, version=cls.version, code_digest=source_digest(cls),
                  params=node.semantic_params(), input_digests=digests)
        return cache_key(**kw), key_document(**kw)

    # ------------------------------------------------------------------------------
    def _run_node(self, node: Node, values: dict, digests: dict) -> NodeRecord:
        cls = node.stage_cls
        inputs = {port: values[up][up_port] for port, (up, up_port) in node.inputs.items()}
        input_digests = {port: digests[up][up_port] for port, (up, up_port) in node.inputs.items()}
        key, doc = self._key(node, cls(node.params), input_digests)
        t0 = time.perf_counter()
        peak = PeakMemory(self.executor.worker_pids())
        self.cache.hold_in_use(key)
        notes: list[str] = []
        found = self._lookup(key)[0]
        if found is not None:
            outputs, manifest = found
            reason, hit, messages = "hit", True, list(manifest.get("messages", []))
        else:
            with self.cache.computing(key):
                # Another process may have finished it meanwhile; under the lock the lookup is
                # authoritative, so a damaged entry is reported and removed only here (once).
                found, damage = self._lookup(key)
                if found is not None:
                    outputs, manifest = found
                    reason, hit, messages = "hit", True, list(manifest.get("messages", []))
                else:
                    if damage is not None:
                        msg = f"cache entry of node {node.name!r} is damaged and is recomputed: {damage}"
                        self.progress.print(f"warning: {msg}")
                        notes.append(f"warning: {msg}")
                        self.cache.delete(key)
                    reason = "corrupt" if damage else miss_reason(self.cache.last_key_doc(node.name), doc)
                    ctx = StageContext(node=node.name, executor=self.executor, progress=self.progress,
                                       cache=self.cache)
                    try:
                        outputs = cls(node.params).run(inputs, ctx)
                    except PropcoverError as exc:
                        raise type(exc)(f"{node.name} ({node.plugin}): {exc}") from exc
                    self._check_ports(node, outputs)
                    seconds = time.perf_counter() - t0
                    messages = ctx.messages
                    manifest = self.cache.put(key, doc, node.name, outputs, seconds, messages)
                    hit = False
        self.cache.remember(node.name, doc)
        values[node.name] = outputs
        digests[node.name] = {port: e["digest"] for port, e in manifest["outputs"].items()}
        return NodeRecord(node.plugin, key, hit, reason, time.perf_counter() - t0, digests[node.name],
                          notes + list(messages), peak.figures(self.executor.worker_pids()))

    def _lookup(self, key: str) -> tuple[Any, str | None]:
        """(entry or None, what is wrong with a damaged entry or None); never deletes."""
        try:
            return self.cache.get(key), None
        except CorruptArtifact as exc:
            return None, str(exc)

    @staticmethod
    def _check_ports(node: Node, outputs: Any) -> None:
        declared = node.stage_cls.outputs
        if not isinstance(outputs, dict) or set(outputs) != set(declared):
            got = sorted(outputs) if isinstance(outputs, dict) else type(outputs).__name__
            raise RuntimeError(f"{node.plugin} (node {node.name!r}) returned {got}, declared {sorted(declared)}")
        for port, tp in declared.items():
            if not isinstance(outputs[port], tp):
                raise RuntimeError(f"{node.plugin} (node {node.name!r}) port {port!r}: "
                                   f"{type(outputs[port]).__name__} is not {tp.__name__}")

    def _log_and_export(self, order: list[str], values: dict, digests: dict, rrd: Path,
                        export: bool = True) -> list[str]:
        assert self.run_dir is not None
        rrd.parent.mkdir(parents=True, exist_ok=True)
        written: list[str] = []
        writer: dict[str, str] = {}  # exported file → the node that wrote it
        rec = None
        if self.record:
            import rerun as rr

            rec = rr.RecordingStream(self.run_name, recording_id=f"{self.run_name}-{self.run_dir.name}")
            rec.save(str(rrd))
        for name in order:
            node = self.pipeline.nodes[name]
            stage = node.stage_cls(node.params)
            if rec is not None:
                stage.log(values[name], rec, name)
            if export:
                for rel in restore_or_export(self.cache, name, stage, values[name], digests[name], self.run_dir):
                    if rel in writer:  # a plugin bug: the second file would replace the first one's
                        raise RuntimeError(f"{rel} is written by node {writer[rel]!r} and again by node {name!r} "
                                           f"({node.plugin}): every exported file needs its own name")
                    writer[rel] = name
                    written.append(rel)
        if rec is not None:
            rec.flush()
            written.append(str(rrd.relative_to(self.run_dir)))
        return written

    def _finish(self, result: RunResult) -> list[str]:
        """Every node's ``Stage.finish`` with the run's timings; their summaries, in run order."""
        assert self.run_dir is not None
        times = RunTimes(float(sum(r.seconds for r in result.nodes.values())), float(result.seconds))
        out = []
        for name, rec in result.nodes.items():
            node = self.pipeline.nodes[name]
            text = node.stage_cls(node.params).finish(result.values[name], self.run_dir, times)
            if text:
                out.append(text)
        return out

    def _write_run_json(self, result: RunResult, until: str | None) -> None:
        assert self.run_dir is not None
        doc = {
            "schema": RUN_SCHEMA,
            "status": result.status,
            "error": result.error,
            "signal": result.signal,
            "seconds": result.seconds,
            "cache_root": str(self.cache.root),
            "until": until,
            "order": list(result.nodes),
            "missing": self.pipeline.missing,
            "nodes": {n: r.__dict__ for n, r in result.nodes.items()},
            "exports": result.exports,
        }
        atomic_write_bytes(self.run_dir / "run.json", json.dumps(doc, indent=2, sort_keys=True).encode())


__all__ = ["Runner", "RunResult", "NodeRecord", "describe_miss", "miss_reason", "VerificationError"]
