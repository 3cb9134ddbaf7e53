"""Typed stage params: dataclasses with ranges, help text and a `semantic` flag.

    @dataclass
    class Params:
        spacing_m: float = param(0.05, gt=0.0, help="point spacing h along isolines [m]")
        workers: int = param(1, ge=1, semantic=False, help="process-pool size")

Non-semantic params (worker counts, progress display) are left out of the cache key.
``build_params`` turns a config mapping into the dataclass and reports unknown keys,
wrong types, non-finite numbers (inf, nan, also inside lists and mappings) and out-of-range
values with the offending name and value; a value interpolated from another key
(``ik.tau_p_m: ${paper.tau_p_m}``) is reported under the key the user set.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from typing import Any

from propcover.core.errors import ConfigError

_MISSING = dataclasses.MISSING


def param(
    default: Any = _MISSING,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[Any, ...] | None = None,
    semantic: bool = True,
    help: str = "",  # noqa: A002 - the natural name
    default_factory: Any = _MISSING,
    link: str | None = None,
) -> Any:
    """A dataclass field with validation metadata. ``link`` (e.g. ``"paper.tau_p_m"``): the
    generated config file sets this param by interpolation, one value for several groups
    (``core/configgen.py``); the default must equal that value."""
    meta = {"ge": ge, "gt": gt, "le": le, "lt": lt, "choices": choices, "semantic": semantic, "help": help,
            "link": link}
    if default_factory is not _MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda d=default: type(d)(d), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def component(family: str, default: str, *, help: str = "", group: str | None = None) -> Any:  # noqa: A002
    """A param naming a component of ``family`` (``propcover.core.component``): its config value
    is a mapping ``{plugin: <name>, <param>: <value>, ...}`` (usually ``${<group>}``, the config
    group of that name; ``group`` defaults to the family), and in the params dataclass a
    ``ComponentSpec`` with the component's typed params."""
    meta = {"ge": None, "gt": None, "le": None, "lt": None, "choices": None, "semantic": True, "help": help,
            "component": family, "group": group or family}
    return dataclasses.field(default_factory=lambda: component_spec(family, {"plugin": default}, family), metadata=meta)


def component_spec(family: str, value: Any, where: str) -> Any:
    """A ``ComponentSpec`` from a config mapping {plugin, params...} (or an existing spec)."""
    from propcover.core.component import Component, ComponentSpec
    from propcover.core.registry import REGISTRY

    if isinstance(value, ComponentSpec):
        return value
    if not isinstance(value, Mapping) or not isinstance(value.get("plugin"), str):
        raise ConfigError(f"{where}: expected a {family} component, {{plugin: <name>, <params>...}}, got {value!r}")
    rest = {k: v for k, v in value.items() if k != "plugin"}
    cls = REGISTRY.get(family, value["plugin"])
    if not issubclass(cls, Component) and not getattr(cls, "usable_as_component", False):
        raise ConfigError(f"{where}.plugin = {value['plugin']!r} is a stage, not a {family} component")
    return ComponentSpec(family, cls.name, build_params(cls.Params, rest, where))


@dataclasses.dataclass
class NoParams:
    """Params of a stage that takes none."""


def _check_type(name: str, value: Any, tp: Any) -> Any:
    """Coerce/validate ``value`` against annotation ``tp``; return the coerced value."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        errors = []
        for alt in typing.get_args(tp):
            if alt is type(None) and value is None:
                return None
            try:
                return _check_type(name, value, alt)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(f"{name}: {value!r} is not a {tp}")
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ConfigError(f"{name}: {value!r} is not one of {list(typing.get_args(tp))}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{name}: expected a list, got {value!r}")
        args = typing.get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(f"{name}: expected {len(args)} values, got {len(value)}")
            return tuple(_check_type(f"{name}[{i}]", v, a) for i, (v, a) in enumerate(zip(value, args)))
        inner = args[0] if args else Any
        seq = [_check_type(f"{name}[{i}]", v, inner) for i, v in enumerate(value)]
        return tuple(seq) if origin is tuple else seq
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{name}: expected a mapping, got {value!r}")
        return dict(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{name} = {value!r} is not a finite number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{name}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{name}: expected true/false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{name}: expected a string, got {value!r}")
        return value
    return value


def _check_range(name: str, value: Any, meta: dict[str, Any]) -> None:
    if meta.get("choices") is not None and value not in meta["choices"]:
        raise ConfigError(f"{name} = {value!r} is not one of {list(meta['choices'])}")
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return
    for op, bound, ok in (
        ("≥", meta.get("ge"), lambda v, b: v >= b),
        (">", meta.get("gt"), lambda v, b: v > b),
        ("≤", meta.get("le"), lambda v, b: v <= b),
        ("<", meta.get("lt"), lambda v, b: v < b),
    ):
        if bound is not None and not ok(value, bound):
            raise ConfigError(f"{name} = {value!r} is out of range: it must be {op} {bound}")


def _non_finite(value: Any, name: str) -> tuple[str, float] | None:
    """(where, value) of the first inf/nan float inside ``value`` (lists and mappings too)."""
    if isinstance(value, float) and not math.isfinite(value):
        return name, value
    if isinstance(value, Mapping):
        items = ((f"{name}.{k}", v) for k, v in value.items())
    elif isinstance(value, (list, tuple)):
        items = ((f"{name}[{i}]", v) for i, v in enumerate(value))
    else:
        return None
    for where, v in items:
        if (bad := _non_finite(v, where)) is not None:
            return bad
    return None


def build_params(cls: type, values: dict[str, Any] | None, where: str,
                 origins: Mapping[str, str] | None = None) -> Any:
    """Make a params dataclass from a config mapping, naming any bad key or value.

    ``origins``: interpolated key → the key the user set (``ik.tau_p_m`` → ``paper.tau_p_m``);
    an error about such a value says ``paper.tau_p_m (used as ik.tau_p_m)``.
    """
    values = dict(values or {})
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise ConfigError(f"{where}: unknown param(s) {unknown}; known: {sorted(fields)}")
    kwargs = {}
    for fname, f in fields.items():
        full = f"{where}.{fname}"
        src = (origins or {}).get(full)
        label = f"{src} (used as {full})" if src and src != full else full
        family = f.metadata.get("component")
        if family is not None:  # a component: its own params, checked by its own dataclass
            v = component_spec(family, values[fname] if fname in values else f.default_factory(),  # type: ignore[misc]
                                src or full)
            kwargs[fname] = v
            continue
        if fname in values:
            if (bad := _non_finite(values[fname], label)) is not None:
                raise ConfigError(f"{bad[0]} = {bad[1]!r} is not a finite number")
            v = _check_type(label, values[fname], hints.get(fname, Any))
        elif f.default is not _MISSING:
            v = f.default
        elif f.default_factory is not _MISSING:  # type: ignore[misc]
            v = f.default_factory()  # type: ignore[misc]
        else:
            raise ConfigError(f"{full} is required")
        _check_range(label, v, dict(f.metadata))
        kwargs[fname] = v
    obj = cls(**kwargs)
    check = getattr(obj, "validate", None)
    if callable(check):
        check(where)  # cross-field checks; raise ConfigError
    return obj


def params_to_dict(obj: Any) -> dict[str, Any]:
    """All params as a plain dict (config round-trip; a component as {plugin, params...})."""
    return {f.name: _plain(getattr(obj, f.name), params_to_dict) for f in dataclasses.fields(obj)}


def semantic_params(obj: Any) -> dict[str, Any]:
    """The params that decide the output (those that go into the cache key; of a component,
    its plugin name and its own semantic params)."""
    return {
        f.name: _plain(getattr(obj, f.name), semantic_params)
        for f in dataclasses.fields(obj)
        if f.metadata.get("semantic", True)
    }


def _plain(v: Any, inner: Any = None) -> Any:
    from propcover.core.component import ComponentSpec

    if isinstance(v, ComponentSpec):
        return {"plugin": v.plugin, **(inner or params_to_dict)(v.params)}
    if isinstance(v, (tuple, list)):
        return [_plain(x, inner) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x, inner) for k, x in v.items()}
    return v


def describe(cls: type) -> list[tuple[str, str, Any, str]]:
    """(name, type, default, help) rows for ``propcover plugins`` and the docs."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not _MISSING else (
            f.default_factory() if f.default_factory is not _MISSING else "required"  # type: ignore[misc]
        )
        tp = hints.get(f.name, Any)
        rows.append((f.name, getattr(tp, "__name__", str(tp)), default, f.metadata.get("help", "")))
    return rows
