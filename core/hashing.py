"""Canonical JSON, array digests and the cache key: small pure functions.

The cache key of a node is a pure function of: the schema version, the stage's family and
name, its plugin version, the digest of its source code, its semantic params, and the
content digests of its inputs by port. Downstream keys use *content* digests of upstream
outputs, not upstream keys, so an upstream re-run that yields identical output stops the
invalidation there.
"""
from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import math
import sys
from typing import Any

import numpy as np

CACHE_SCHEMA = 1


class UnhashableValue(TypeError):
    """A param or metadata value has no canonical JSON form; fail rather than guess."""


def _canon(value: Any, where: str) -> Any:
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            raise UnhashableValue(f"{where}: non-finite float {v!r} has no canonical JSON form")
        return v
    if isinstance(value, (list, tuple)):
        return [_canon(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise UnhashableValue(f"{where}: dict key {k!r} is not a string")
            out[k] = _canon(v, f"{where}.{k}")
        return out
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _canon(getattr(value, f.name), f"{where}.{f.name}") for f in dataclasses.fields(value)}
    raise UnhashableValue(f"{where}: a {type(value).__name__} cannot be hashed into a cache key")


def canonical_json(value: Any, where: str = "value") -> str:
    """Deterministic JSON: sorted keys, no whitespace, no NaN; raises on unhashable values."""
    return json.dumps(_canon(value, where), sort_keys=True, separators=(",", ":"), allow_nan=False)


def digest_array(a: np.ndarray) -> str:
    """sha256 over dtype, shape and the C-ordered bytes of an array."""
    a = np.ascontiguousarray(a)
    h = hashlib.sha256()
    h.update(a.dtype.str.encode())
    h.update(repr(a.shape).encode())
    h.update(a.tobytes())
    return h.hexdigest()


def source_digest(cls: type) -> str:
    """sha256 of the source of the module defining ``cls`` and of its declared code deps.

    A stage may list extra modules in ``code_deps`` (module names) whose source also
    determines its output; everything else is covered by the plugin ``version``.
    """
    h = hashlib.sha256()
    modules = [cls.__module__, *getattr(cls, "code_deps", ())]
    for name in modules:
        mod = sys.modules.get(name)
        if mod is None:
            __import__(name)
            mod = sys.modules[name]
        try:
            src = inspect.getsource(mod)
        except (OSError, TypeError):
            src = ""
        h.update(name.encode())
        h.update(src.encode())
    return h.hexdigest()


def cache_key(
    *,
    family: str,
    name: str,
    version: str,
    code_digest: str,
    params: dict[str, Any],
    input_digests: dict[str, str],
) -> str:
    """The node's cache key: sha256 of the canonical JSON of everything that decides its output."""
    doc = {
        "schema": CACHE_SCHEMA,
        "stage": f"{family}/{name}",
        "version": version,
        "code": code_digest,
        "params": params,
        "inputs": dict(sorted(input_digests.items())),
    }
    return hashlib.sha256(canonical_json(doc, where=f"{family}/{name}").encode()).hexdigest()


def key_document(**kw: Any) -> dict[str, Any]:
    """The same fields as :func:`cache_key`, kept in the cache so a miss can say what changed."""
    return {
        "schema": CACHE_SCHEMA,
        "stage": f"{kw['family']}/{kw['name']}",
        "version": kw["version"],
        "code": kw["code_digest"],
        "params": _canon(kw["params"], "params"),
        "inputs": dict(sorted(kw["input_digests"].items())),
    }
