"""Seeds of randomised steps, derived from what the cache key covers: the one helper.

A randomised step (a lift-off planner query, its restarts and retries, the shortcutting,
a GTSP search) gets its seed from ``derive_seed(seed param, step label, ids from the
stage's inputs, attempt)``, never from process state (call order, worker, how many RNGs a
library made before), so that its result is a function of the node's cache key.
"""
from __future__ import annotations

import hashlib
import json

SEED_MODULUS = 2**31 - 2  # seeds lie in [1, 2³¹ − 2]: positive and 31-bit, as OMPL and LKH accept them


def derive_seed(*parts: int | str) -> int:
    """A seed in [1, 2³¹ − 2]: sha256 of the JSON of ``parts`` (ints and strings only)."""
    for x in parts:
        if isinstance(x, bool) or not isinstance(x, (int, str)):
            raise TypeError(f"derive_seed takes ints and strings, got {x!r} ({type(x).__name__})")
    digest = hashlib.sha256(json.dumps([p if isinstance(p, str) else int(p) for p in parts],
                                       separators=(",", ":")).encode()).digest()
    return 1 + int.from_bytes(digest[:8], "big") % SEED_MODULUS
