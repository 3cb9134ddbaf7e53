"""Progress display: rich bars on a terminal, plain start/end lines otherwise (CI, logs)."""
from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import TypeVar

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress as RichProgress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

T = TypeVar("T")


class Progress:
    """One display for a whole run; stages get it through ``ctx.track`` / ``ctx.map``."""

    def __init__(self, enabled: bool = True, console: Console | None = None) -> None:
        self.console = console or Console(stderr=True, highlight=False, soft_wrap=True)
        self.enabled = enabled
        self.live = enabled and self.console.is_terminal
        self._rich: RichProgress | None = None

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
        for x in items:
            yield x
            n += 1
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

        def close(completed: bool = True) -> None:
            if completed and self.enabled and total > 1:
                self.console.print(f"  {desc}: {total} items in {time.perf_counter() - t0:.1f} s", markup=False)

        return (lambda k=1: None), close


def quiet() -> Progress:
    """A progress object that shows nothing (library use, tests)."""
    return Progress(enabled=False, console=Console(file=sys.stderr, quiet=True))
