"""Timing helper shared by the bench scripts (imported as a sibling: they run as ``python bench/X.py``)."""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def best_wall(fn: Callable[[], T], repeat: int) -> tuple[T, float]:
    """(last result, best wall time [s] of ``repeat`` calls of ``fn``)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best
