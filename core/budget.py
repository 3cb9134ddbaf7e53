"""The wall-clock safety net of budgeted steps (lift-off queries, GTSP searches).

A budgeted step stops on a deterministic count (iterations, states checked, trials), so
its result is a function of its inputs. ``SafetyClock`` only guards against a runaway:
``expired()`` tells the step to stop, and ``fail(...)`` raises ``SafetyTimeExceeded``, so
the node fails loudly instead of caching a result that depends on the machine's load.
"""
from __future__ import annotations

import time
from collections.abc import Callable

from propcover.core.errors import SafetyTimeExceeded


class SafetyClock:
    """A wall-clock (or CPU-clock) limit started at construction; ``limit_s = None`` never expires."""

    def __init__(self, limit_s: float | None, clock: Callable[[], float] = time.perf_counter) -> None:
        self.limit_s = limit_s
        self.clock = clock
        self.t0 = clock()
        self.fired = False

    def elapsed_s(self) -> float:
        return self.clock() - self.t0

    def expired(self) -> bool:
        """True (and remembered in ``fired``) once the limit is reached."""
        if not self.fired and self.limit_s is not None and self.elapsed_s() >= self.limit_s:
            self.fired = True
        return self.fired

    def fail(self, what: str, budget: str, param: str) -> SafetyTimeExceeded:
        """The error to raise when the clock fired: names the step, its budget and the param to change."""
        return SafetyTimeExceeded(
            f"{what} ran past its safety time of {self.limit_s:g} s (after {self.elapsed_s():.1f} s) before "
            f"its budget ({budget}) decided; a time-limited result would depend on the machine's load, so none "
            f"is kept or cached. Raise {param} on a slow or busy machine, or lower the budget")
