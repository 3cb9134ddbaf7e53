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
    """``m = PeakMemory(worker_pids)`` resets the peaks of this process and of the workers; after
    the work, ``m.figures(worker_pids_now)`` → {"main": MiB, "workers": MiB} (a pool may start
    during the work: its workers' peaks are their whole lives)."""

    def __init__(self, workers: Iterable[int] = ()) -> None:
        self.workers = list(workers)
        for pid in [os.getpid(), *self.workers]:
            _reset(pid)

    def figures(self, workers: Iterable[int] = ()) -> dict[str, float | None]:
        main = peak_rss_mb(os.getpid())
        peaks = [peak_rss_mb(pid) for pid in sorted(set(self.workers) | set(workers))]
        known = [p for p in peaks if p is not None]
        return {"main": None if main is None else round(main, 1),
                "workers": round(sum(known), 1) if known else (0.0 if not peaks else None)}
