"""The stage protocol: what every plugin of every family declares and implements.

A stage is a class with
  family, name, version    who it is (``version`` is bumped for changes its code digest
                           cannot see: in a library outside propcover it calls; the code of
                           every propcover module it imports is hashed automatically)
  Params                   a typed params dataclass (see ``propcover.core.params``)
  inputs, outputs          named ports -> artifact type, checked before anything runs
  run(inputs, ctx)         pure function of params and inputs -> {port: artifact}
  log(outputs, rec)        writes its outputs to a rerun recording (called on hits too)
  export(outputs, folder)  writes user-facing files into the run folder (on hits the runner
                           writes the cached files back: ``core/exports.py``)
  check(outputs)           raises VerificationError to fail the run (verifier stages)
  finish(outputs, folder, run)
                           after a successful run: completes the stage's exports with what
                           only the runner knows (its timings) and returns a summary to print
  validate()               checks of the params and the files they name, run for every node
                           before any node is computed (the runner's validation pass)

Stages must be deterministic for fixed params and inputs (seeds belong in params).
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from propcover.core.params import NoParams

T = TypeVar("T")
R = TypeVar("R")


@dataclass(frozen=True)
class RunTimes:
    """What only the runner knows of a finished run (for ``Stage.finish``)."""

    computation_time_s: float  # Σ of the nodes' seconds (a cache hit counts its lookup)
    wall_time_s: float  # the run's wall time (run.json ``seconds``)


@dataclass
class StageContext:
    """What the runner gives a stage while it runs."""

    node: str
    executor: Any  # propcover.core.executors.Executor
    progress: Any  # propcover.core.progress.Progress
    messages: list[str] = field(default_factory=list)
    cache: Any = None  # propcover.core.cache.Cache of the run (None: no item reuse)

    def map(self, fn: Callable[[T], R], items: Sequence[T], desc: str = "") -> list[R]:
        """Ordered data-parallel map over the configured executor, with a progress bar."""
        return self.executor.map(fn, list(items), desc=f"{self.node}: {desc}" if desc else self.node,
                                 progress=self.progress)

    def track(self, items: Iterable[T], total: int | None = None, desc: str = "") -> Iterator[T]:
        """A progress bar over a serial loop inside the stage."""
        return self.progress.track(items, total=total, desc=f"{self.node}: {desc}" if desc else self.node)

    def note(self, message: str) -> None:
        """A message for the user, shown after the stage and kept in run.json."""
        self.messages.append(message)
        self.progress.print(f"[{self.node}] {message}")

    def detail(self, message: str) -> None:
        """A fact for inspection (run.json's messages) that asks nothing of the user: not printed."""
        self.messages.append(message)

    def item(self, name: str, code: type, params: dict[str, Any], inputs: dict[str, Any],
             compute: Callable[[], dict[str, Any]]) -> tuple[dict[str, Any], bool]:
        """Work below the node, cached by its own key: ``(outputs, hit)``.

        ``compute()`` returns ``{port: artifact}``, a pure function of ``params`` (plain
        values) and ``inputs`` (artifacts, keyed by their content digests); ``code`` is a
        class whose module closure is that function's code (as a stage's code digest). Two
        stages that ask for the same item share it: the lazy lift-off loop of hl_graph solves
        the guide's GTSP with the guide node's solver, and the guide node finds that tour.
        Without a cache (a stage run outside the runner) the item is computed.
        """
        if self.cache is None:
            return compute(), False
        from propcover.core.artifacts import content_digest
        from propcover.core.hashing import cache_key, key_document, source_digest

        kw = dict(family="item", name=name, version=str(getattr(code, "version", "1")),
                  code_digest=source_digest(code), params=params,
                  input_digests={k: content_digest(v) for k, v in inputs.items()})
        from propcover.core.artifacts import CorruptArtifact

        key = cache_key(**kw)
        try:
            found = self.cache.get(key)
        except CorruptArtifact:  # a damaged item is recomputed (and replaced by put)
            found = None
        if found is not None:
            return found[0], True
        outputs = compute()
        self.cache.put(key, key_document(**kw), f"item:{name}", outputs, 0.0, [])
        return outputs, False


class Stage:
    """Base class of all stages. Subclass, fill the class attributes, decorate with ``@register``."""

    family: ClassVar[str]
    name: ClassVar[str]
    version: ClassVar[str] = "1"
    Params: ClassVar[type] = NoParams
    inputs: ClassVar[dict[str, type]] = {}
    outputs: ClassVar[dict[str, type]] = {}
    description: ClassVar[str] = ""

    def __init__(self, params: Any | None = None) -> None:
        self.params = params if params is not None else self.Params()

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        raise NotImplementedError

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        """Log ``outputs`` to the rerun recording ``rec`` under entity ``path``."""

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        """Write user-facing files for ``outputs`` into ``folder``; return every file written.

        A function of ``outputs`` and the params (and of ``export_inputs``): the runner keeps
        the files in the cache and writes them back on the next run instead of calling this
        (``core/exports.py``)."""
        return []

    def export_inputs(self, folder: Path) -> dict[str, Any] | None:
        """What ``export`` reads from the run folder besides the outputs (JSON values, part
        of the exported files' cache key), or None if that differs from run to run (the
        playback stage's bag stamped with the run's start): then nothing is cached."""
        return {}

    def input_files(self) -> list[Path]:
        """Files named in the params whose *content* decides the output.

        The runner hashes their bytes into the cache key, so editing a mesh or URDF in
        place invalidates the entry even though the path (the param) is unchanged.
        """
        return []

    def validate(self) -> None:
        """Raise a ``PropcoverError`` if the params or the files they name are bad input.

        The runner calls it for every node before it computes the first one, so a broken
        mesh or URDF stops the run with nothing computed or cached. It must be cheap and need
        no inputs (the upstream outputs do not exist yet); the same checks must also run in
        ``run`` (a stage is usable without the runner). Params-only checks belong in the
        params dataclass's ``validate(where)``; this hook is for what needs the files.
        """

    def finish(self, outputs: dict[str, Any], folder: Path, run: RunTimes) -> str | None:
        """After a successful run with a run folder (exports written): add the run's timings to
        this stage's exports if it reports them, and return a summary for the terminal."""
        return None

    def check(self, outputs: dict[str, Any]) -> None:
        """Raise ``VerificationError`` if ``outputs`` must not be presented as a result.

        Called by the runner on hits and misses alike, before anything is exported; a
        verifier stage uses it to fail the run (non-zero exit) on a failed verification.
        """
