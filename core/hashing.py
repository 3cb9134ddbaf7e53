"""Canonical JSON, array digests and the cache key: small pure functions.

The cache key of a node is a pure function of: the schema version, the stage's family and
name, its plugin version, the digest of its source code, its semantic params, and the
content digests of its inputs by port. Downstream keys use *content* digests of upstream
outputs, not upstream keys, so an upstream re-run that yields identical output stops the
invalidation there.
"""
from __future__ import annotations

import ast
import dataclasses
import functools
import hashlib
import importlib.util
import json
import math
import os
from pathlib import Path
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


PACKAGE = "propcover"


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    """Drop the docstring of the module and of every class and function (in place)."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def _module_spec(name: str) -> Any:
    try:
        return importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None


def _import_names(tree: ast.AST, name: str, is_package: bool, package: str = PACKAGE) -> tuple[list[str], list[str]]:
    """(modules the source imports, ``from pkg import sub`` names that are modules only if
    ``pkg.sub`` exists), anywhere in it (lazy imports in functions too); sorted, from the syntax
    tree alone (what :func:`_imported_modules` then resolves against the installed packages)."""
    here = name if is_package else name.rpartition(".")[0]
    mods: set[str] = set()
    maybe: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            mods.add(mod)
            for a in node.names:
                if a.name != "*" and (mod == package or mod.startswith(package + ".")):
                    maybe.add(f"{mod}.{a.name}")
    return sorted(mods), sorted(maybe)


def _imported_modules(names: tuple[list[str], list[str]], package: str = PACKAGE) -> set[str]:
    """The ``package`` modules of :func:`_import_names`' lists, with the packages Python imports
    on the way; ``from pkg import sub`` counts ``pkg.sub`` when that is a module."""
    mods, maybe = names
    out = set(mods) | {m for m in maybe if _module_spec(m) is not None}
    found = set()
    for m in out:
        if not (m == package or m.startswith(package + ".")):
            continue
        parts = m.split(".")  # the module and the packages Python imports on the way
        found.update(".".join(parts[:k]) for k in range(1, len(parts) + 1))
    return found


CODE_MEMO_SCHEMA = 1  # bump when what a memo entry holds changes


class CodeMemo:
    """:func:`module_code`'s syntax-tree work kept in one JSON file between runs: {sha256 of a
    module's name and source bytes: [code digest, import names]}, so a run does not parse every
    module again (0.5 s for 150 modules). :meth:`save` writes back the entries this process
    used, so the file holds today's code only. An entry matches only the exact source it was
    parsed from; a file that does not read as a memo is ignored."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.used: dict[str, list[Any]] = {}
        self.known: dict[str, list[Any]] = {}
        try:
            doc = json.loads(self.path.read_bytes())
            if isinstance(doc, dict) and doc.get("schema") == CODE_MEMO_SCHEMA and isinstance(doc.get("modules"), dict):
                self.known = doc["modules"]
        except (OSError, ValueError):
            pass

    def get(self, key: str) -> tuple[str, tuple[list[str], list[str]]] | None:
        e = self.known.get(key)
        if not (isinstance(e, list) and len(e) == 3 and isinstance(e[0], str)
                and all(isinstance(x, list) for x in e[1:])):
            return None
        self.used[key] = e
        return e[0], (list(e[1]), list(e[2]))

    def put(self, key: str, digest: str, names: tuple[list[str], list[str]]) -> None:
        self.used[key] = self.known[key] = [digest, names[0], names[1]]

    def save(self) -> None:
        """Write the used entries (temp file + rename, no fsync: a torn file is not a memo)."""
        if set(self.used) == set(self.known) and self.path.exists():
            return
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(json.dumps({"schema": CODE_MEMO_SCHEMA, "modules": self.used}, sort_keys=True))
            os.replace(tmp, self.path)
        except OSError:
            tmp.unlink(missing_ok=True)  # a read-only cache: the digests are the same without the memo


_MEMO: dict[str, CodeMemo | None] = {"memo": None}


def use_code_memo(memo: CodeMemo | None) -> None:
    """Let :func:`module_code` read and fill ``memo`` (None: parse every module)."""
    _MEMO["memo"] = memo


def _tree_facts(name: str, src: bytes, origin: str, is_package: bool, package: str) -> tuple[str, tuple[list[str], list[str]]]:
    """(code digest, import names) of a module's source: from the memo when it holds this
    exact source, else parsed."""
    memo = _MEMO["memo"]
    key = hashlib.sha256(f"{name}\0{int(is_package)}\0{package}\0".encode() + src).hexdigest()
    found = memo.get(key) if memo is not None else None
    if found is not None:
        return found
    tree = _strip_docstrings(ast.parse(src, filename=origin))
    digest = hashlib.sha256(ast.dump(tree, annotate_fields=True, include_attributes=False).encode()).hexdigest()
    names = _import_names(tree, name, is_package, package)
    if memo is not None:
        memo.put(key, digest, names)
    return digest, names


@functools.lru_cache(maxsize=None)
def module_code(name: str, package: str = PACKAGE) -> tuple[str, frozenset[str]]:
    """(digest of the module's code, the propcover modules it imports) for module ``name``.

    The digest hashes the module's syntax tree without docstrings, so comments, docstrings
    and formatting do not change it; one character of code (a constant, an operator) does.
    A module without Python source (a C extension, a namespace) hashes its name only.
    """
    spec = _module_spec(name)
    origin = getattr(spec, "origin", None) if spec is not None else None
    if not origin or not str(origin).endswith(".py"):
        return hashlib.sha256(f"{name}:no-source".encode()).hexdigest(), frozenset()
    is_package = spec.submodule_search_locations is not None
    digest, names = _tree_facts(name, Path(origin).read_bytes(), str(origin), is_package, package)
    return digest, frozenset(_imported_modules(names, package) - {name})


def code_closure(module: str, package: str = PACKAGE) -> dict[str, str]:
    """{module: code digest} of ``module`` and every ``package`` module it imports, transitively."""
    seen: dict[str, str] = {}
    todo = [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        digest, imports = module_code(m, package)
        seen[m] = digest
        todo.extend(sorted(imports - set(seen)))
    return dict(sorted(seen.items()))


def source_digest(cls: type) -> str:
    """The digest of the code that decides a stage's output: its module and every propcover
    module that module imports, transitively (computed from the import graph; docstrings,
    comments and formatting ignored). What the import graph cannot see (a library outside
    propcover) is covered by the plugin ``version``. A third-party stage's own package
    counts too (its top-level package name)."""
    top = cls.__module__.split(".")[0]
    closure = code_closure(cls.__module__)
    if top != PACKAGE:
        closure.update(code_closure(cls.__module__, top))
    h = hashlib.sha256()
    for name, digest in sorted(closure.items()):
        h.update(f"{name}:{digest}\n".encode())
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
