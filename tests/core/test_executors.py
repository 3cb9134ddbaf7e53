"""The process pool sends each artifact of its items once per run, with the items' values unchanged."""
from __future__ import annotations

import numpy as np

from propcover.core.artifacts import content_digest
from propcover.core.executors import ProcessExecutor, SerialExecutor
from propcover.plugins.gtsp.artifacts import GTSPInstance


def _instance(seed: int, n: int = 300) -> GTSPInstance:
    rng = np.random.default_rng(seed)
    return GTSPInstance(set_of_node=np.arange(n) // 3, cost=rng.uniform(1, 2, size=(n, n)), name=f"i{seed}")


def test_artifacts_are_written_once_and_arrive_unchanged():
    a, b = _instance(1), _instance(2)
    items = [a, b, a, a, b, a]
    ex = ProcessExecutor(2)
    try:
        got = ex.map(content_digest, items)
        store = ex._store
        assert store is not None and len(list(store.glob("*.pkl"))) == 2  # one file per object, not per item
        assert got == SerialExecutor().map(content_digest, items)
        assert ex.map(content_digest, [b]) == [content_digest(b)]  # one item: run here, as before
    finally:
        ex.close()
    assert not store.exists()  # the files go with the executor


def test_an_artifact_held_by_the_function_is_written_once_too():
    """A ``functools.partial`` of a function and an artifact (as the IK stage maps its setup)
    sends the artifact once, not with every item."""
    import functools

    a = _instance(3)
    ex = ProcessExecutor(2)
    try:
        got = ex.map(functools.partial(isinstance, a), [GTSPInstance, int, GTSPInstance, str])
        assert got == [True, False, True, False]
        assert len(list(ex._store.glob("*.pkl"))) == 1
    finally:
        ex.close()
