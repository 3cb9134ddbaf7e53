"""Peak resident memory of a node: the runner's own process and the executor's workers.

Linux keeps each process's peak resident set size (``VmHWM`` in ``/proc/<pid>/status``) and
lets the owner reset it (writing ``5`` to ``/proc/<pid>/clear_refs``), so the peak *during*
one node is: reset before it, read after it. The figure goes into run.json
(``nodes.<node>.memory_mb``: ``main`` and ``workers``, the sum of the workers' peaks; their
sum bounds what the node needed at once). Where /proc is not there (not Linux) the figures are
None; measuring never fails a run.
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

PROC = Path("/proc")


def _reset(pid: int) -> None:
    try:
        (PROC / str(pid) / "clear_refs").write_text("5")
    except OSError:
        pass


def peak_rss_mb(pid: int) -> float | None:
    """``VmHWM`` of process ``pid`` [MiB] (its peak resident set since the last reset), or None."""
    try:
        for line in (PROC / str(pid) / "status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        return None
    return None


class PeakMemory:
    """``with PeakMemory(worker_pids) as m: ...`` then ``m.figures()`` → {"main": MiB, "workers": MiB}."""

    def __init__(self, workers: Iterable[int] = ()) -> None:
        self.workers = list(workers)
        self._workers_after: list[int] = []

    def __enter__(self) -> "PeakMemory":
        _reset(os.getpid())
        for pid in self.workers:
            _reset(pid)
        return self

    def finish(self, workers: Iterable[int]) -> None:
        """The workers alive at the end (a pool may start during the node)."""
        self._workers_after = list(workers)

    def __exit__(self, *exc: object) -> None:
        return None

    def figures(self) -> dict[str, float | None]:
        main = peak_rss_mb(os.getpid())
        peaks = [peak_rss_mb(pid) for pid in sorted(set(self.workers) | set(self._workers_after))]
        known = [p for p in peaks if p is not None]
        return {"main": None if main is None else round(main, 1),
                "workers": round(sum(known), 1) if known else (0.0 if not peaks else None)}
