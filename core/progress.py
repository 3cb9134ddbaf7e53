"""Progress display: rich bars on a terminal, plain start/end lines otherwise (CI, logs).

Without a terminal, a stage that runs longer than ``heartbeat_s`` (30 s) prints a line
every ``heartbeat_s`` saying what it is doing (the current loop's count and, once an item is
done, the time left at its rate so far), so a log file shows a long stage is alive and when it
should end.
"""
from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress as RichProgress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

T = TypeVar("T")


class Progress:
    """One display for a whole run; stages get it through ``ctx.track`` / ``ctx.map``."""

    def __init__(self, enabled: bool = True, console: Console | None = None, heartbeat_s: float = 30.0) -> None:
        self.console = console or Console(stderr=True, highlight=False, soft_wrap=True)
        self.enabled = enabled
        self.live = enabled and self.console.is_terminal
        self.heartbeat_s = float(heartbeat_s)
        self._rich: RichProgress | None = None
        #: plain display: (desc, done, total, the loop's start [perf_counter s])
        self._task: tuple[str, int, int | None, float] | None = None

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """While a stage runs: without a terminal, a heartbeat line every ``heartbeat_s``
        (elapsed time and the current loop's progress); nothing on a terminal (the bars show it)."""
        if not self.enabled or self.live or self.heartbeat_s <= 0:
            yield
            return
        stop = threading.Event()
        t0 = time.perf_counter()

        def beat() -> None:
            while not stop.wait(self.heartbeat_s):
                task = self._task
                doing = ""
                if task is not None:
                    desc, done, total, started = task
                    desc = desc.removeprefix(f"{name}: ")  # the stage's loops are named "<node>: <what>"
                    doing = f": {desc} {done}/{total}" if total else f": {desc} {done}"
                    if total and 0 < done < total:
                        left = (time.perf_counter() - started) / done * (total - done)
                        doing += f", ~{eta_text(left)} left"
                self.console.print(f"  … {name} still running, {time.perf_counter() - t0:.0f} s{doing}", markup=False)

        thread = threading.Thread(target=beat, name=f"heartbeat-{name}", daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
            self._task = None

    def __enter__(self) -> "Progress":
        if self.live:
            self._rich = RichProgress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TimeElapsedColumn(), TimeRemainingColumn(), console=self.console, transient=True,
            )
            self._rich.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._rich is not None:
            self._rich.__exit__(None, None, None)
            self._rich = None

    def print(self, message: str) -> None:
        if self.enabled:
            self.console.print(message, markup=False)

    def track(self, items: Iterable[T], total: int | None = None, desc: str = "") -> Iterator[T]:
        if total is None and hasattr(items, "__len__"):
            total = len(items)  # type: ignore[arg-type]
        if self._rich is not None:
            task = self._rich.add_task(desc, total=total)
            try:
                for x in items:
                    yield x
                    self._rich.advance(task)
            finally:
                self._rich.remove_task(task)
            return
        t0 = time.perf_counter()
        n = 0
        self._task = (desc, 0, total, t0)
        for x in items:
            yield x
            n += 1
            self._task = (desc, n, total, t0)
        self._task = None
        if self.enabled and (total or 0) > 1:
            self.console.print(f"  {desc}: {n} items in {time.perf_counter() - t0:.1f} s", markup=False)

    def bar(self, desc: str, total: int):
        """A manual bar: returns (advance(k), close(completed=True)) callables; the plain
        display's summary line is printed only for a completed loop."""
        if self._rich is not None:
            task = self._rich.add_task(desc, total=total)
            rich = self._rich
            return (lambda k=1: rich.advance(task, k)), (lambda completed=True: rich.remove_task(task))
        t0 = time.perf_counter()
        self._task = (desc, 0, total, t0)
        done = [0]

        def advance(k: int = 1) -> None:
            done[0] += k
            self._task = (desc, done[0], total, t0)

        def close(completed: bool = True) -> None:
            self._task = None
            if completed and self.enabled and total > 1:
                self.console.print(f"  {desc}: {total} items in {time.perf_counter() - t0:.1f} s", markup=False)

        return advance, close


def eta_text(seconds: float) -> str:
    """``42 s``, ``7 min`` or ``2.5 h``: a time left, as precise as an estimate deserves."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def quiet() -> Progress:
    """A progress object that shows nothing (library use, tests)."""
    return Progress(enabled=False, console=Console(file=sys.stderr, quiet=True))
