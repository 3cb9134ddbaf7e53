"""Checks of the command line and the composed config before Hydra runs anything.

``propcover run`` hands its command line to Hydra, which composes the config and then, before
our task function is called, *instantiates* what the config names: callbacks, the launcher and
the sweeper (``_target_`` is a Python import path that Hydra calls), and the logging handlers
(``class`` / ``()`` in ``hydra.job_logging``). So a config could run arbitrary Python
(``+hydra.callbacks.x._target_=os.makedirs``), and a bad group option (``gtsp=nonexistent``)
ends in Hydra's multi-line report and exit code 1. :func:`check_command_line` composes the
config the way Hydra is about to and refuses, with one :class:`ConfigError` line:

* an override Hydra cannot parse, or a config it cannot compose;
* an unknown option of a config group, naming the group, the value and the options;
* a Hydra callback other than the ones propcover ships (:data:`SHIPPED_CALLBACKS`);
* a launcher or sweeper ``_target_`` that is not one of the installed Hydra plugins' own,
  and a logging ``class`` / ``()`` that none of the installed logging configs names;
* ``_target_`` anywhere else (configs select plugins by ``plugin: <name>`` only).

:func:`check_app_config` is the part that needs no Hydra: ``_target_`` keys and non-finite
floats anywhere in the resolved app config; the runner's entry point calls it for every job
(a sweep's jobs are composed by the launcher). :func:`interpolation_origins` maps a key whose
value is ``${other.key}`` to the key the user typed, so errors name that one.
"""
from __future__ import annotations

import math
import os
import re
from collections.abc import Iterator, Mapping
from typing import Any

from propcover.core.errors import ConfigError

CONFIG_MODULE = "pkg://propcover.configs"
CONFIG_NAME = "config"
TARGET = "_target_"
# name -> _target_ of the Hydra callbacks configs/config.yaml ships (a test keeps them equal)
SHIPPED_CALLBACKS = {"sweep_status": "propcover.core.app.SweepStatus"}
_CODE_GROUPS = {"hydra/launcher": "hydra.launcher", "hydra/sweeper": "hydra.sweeper"}
_LOGGING_GROUPS = {"hydra/job_logging": "hydra.job_logging", "hydra/hydra_logging": "hydra.hydra_logging"}
_LOGGING_CALLABLE_KEYS = ("class", "()")
_INTERPOLATION = re.compile(r"\$\{([A-Za-z_][\w-]*(?:\.[\w-]+)*)\}")


# ------------------------------------------------------------------------------- walking
def _walk(value: Any, path: str) -> Iterator[tuple[str, Any]]:
    """(dotted path, value) of every node of a plain container, parents before children."""
    yield path, value
    if isinstance(value, Mapping):
        for k, v in value.items():
            yield from _walk(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _walk(v, f"{path}[{i}]")


def _leaf_key(path: str) -> str:
    return path.rsplit(".", 1)[-1]


def interpolation_origins(raw: Mapping[str, Any]) -> dict[str, str]:
    """``{"ik.tau_p_m": "paper.tau_p_m"}``: keys whose unresolved value is exactly ``${key}``,
    mapped (through chains) to the key that holds the literal value the user set."""
    direct: dict[str, str] = {}
    for path, v in _walk(raw, ""):
        if isinstance(v, str) and (m := _INTERPOLATION.fullmatch(v.strip())):
            direct[path] = m.group(1)
    out = {}
    for path in direct:
        seen, src = {path}, direct[path]
        while src in direct and src not in seen:
            seen.add(src)
            src = direct[src]
        out[path] = src
    return out


def user_key(path: str, origins: Mapping[str, str] | None) -> str:
    """``paper.tau_p_m (used as ik.tau_p_m)`` for an interpolated key, else the key itself."""
    src = (origins or {}).get(path)
    return f"{src} (used as {path})" if src and src != path else path


def _target_error(path: str, value: Any) -> ConfigError:
    return ConfigError(
        f"{path} = {value!r}: a config may not name Python to run (`_target_` is an import path Hydra "
        "would call); configs select plugins by their registered name, `plugin: <name>` "
        "(see `propcover plugins`)")


def check_no_targets(container: Mapping[str, Any]) -> None:
    """Refuse a ``_target_`` key anywhere in the app config (the part outside ``hydra``)."""
    for path, v in _walk({k: v for k, v in container.items() if k != "hydra"}, ""):
        if path and _leaf_key(path) == TARGET:
            raise _target_error(path, v)


def check_app_config(container: Mapping[str, Any], origins: Mapping[str, str] | None = None) -> None:
    """Refuse ``_target_`` keys and non-finite floats (inf, nan) anywhere in the resolved app
    config (the part outside ``hydra``); errors name the key the user typed."""
    check_no_targets(container)
    for path, v in _walk({k: v for k, v in container.items() if k != "hydra"}, ""):
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{user_key(path, origins)} = {v!r} is not a finite number")


# --------------------------------------------------------------------------- hydra config
def _allowed_callables(repo: Any) -> tuple[set[tuple[str, str]], set[str]]:
    """({(path, _target_)} of the installed launchers and sweepers, {class/() values} of the
    installed logging configs): what a composed config may name."""
    from hydra.core.object_type import ObjectType
    from omegaconf import OmegaConf

    targets: set[tuple[str, str]] = set()
    for group, package in _CODE_GROUPS.items():
        for option in repo.get_group_options(group, ObjectType.CONFIG):
            res = repo.load_config(f"{group}/{option}")
            if res is None:
                continue
            node = OmegaConf.to_container(res.config, resolve=False)
            for path, v in _walk(node, package):
                if _leaf_key(path) == TARGET and isinstance(v, str):
                    targets.add((path, v))
    logging: set[str] = set()
    for group in _LOGGING_GROUPS:
        for option in repo.get_group_options(group, ObjectType.CONFIG):
            res = repo.load_config(f"{group}/{option}")
            if res is None:
                continue
            for path, v in _walk(OmegaConf.to_container(res.config, resolve=False), ""):
                if _leaf_key(path) in _LOGGING_CALLABLE_KEYS and isinstance(v, str):
                    logging.add(v)
    return targets, logging


def check_hydra_config(hydra_cfg: Mapping[str, Any], repo: Any) -> None:
    """Refuse callbacks, ``_target_`` and logging callables the installed configs do not ship."""
    targets, logging = _allowed_callables(repo)
    callbacks = hydra_cfg.get("callbacks") or {}
    for name, cb in callbacks.items():
        target = cb.get(TARGET) if isinstance(cb, Mapping) else None
        if SHIPPED_CALLBACKS.get(name) != target:
            raise ConfigError(
                f"hydra.callbacks.{name} ({TARGET} = {target!r}): propcover runs only the Hydra callbacks it "
                f"ships ({', '.join(sorted(SHIPPED_CALLBACKS))}); a config may not add callbacks, they run "
                "Python code the config names")
    for path, v in _walk(hydra_cfg, "hydra"):
        if path.startswith("hydra.callbacks."):
            continue  # checked above
        key = _leaf_key(path)
        if key == TARGET and (path, v) not in targets:
            raise _target_error(path, v)
        in_logging = any(path.startswith(p + ".") for p in _LOGGING_GROUPS.values())
        if in_logging and key in _LOGGING_CALLABLE_KEYS and v not in logging:
            raise ConfigError(f"{path} = {v!r}: the logging config may only name the handlers, formatters and "
                              "filters of Hydra's own logging configs (it would call this one)")


def _one_line(exc: BaseException) -> str:
    """Hydra's and OmegaConf's messages span lines (and list the search path): keep the gist."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = [ln for ln in lines if not ln.lower().startswith(("config search path", "provider=", "full_key",
                                                              "object_type", "set the environment"))]
    return "; ".join(keep[:3]) or type(exc).__name__


def _check_group_options(parsed: list[Any], repo: Any) -> None:
    """An unknown option of a config group: one line naming the group, value and options."""
    from hydra.core.object_type import ObjectType

    for o in parsed:
        if o.is_delete() or o.value() is None:
            continue
        group = o.key_or_group
        if not repo.group_exists(group):
            continue
        values = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.value()]
        options = repo.get_group_options(group, ObjectType.CONFIG)
        for v in values:
            if isinstance(v, str) and v not in options:
                raise ConfigError(f"{o.input_line}: config group {group!r} has no option {v!r}; "
                                  f"available: {', '.join(options) or '(none)'}")


def check_command_line(argv: list[str]) -> None:
    """Compose the config as ``propcover run ARGV`` will and refuse what must not run (module doc).

    Help, ``--cfg``, ``--info`` and shell completion are left to Hydra. This mirrors Hydra's
    own ``_run_hydra`` (its search path, config loader and run mode) through Hydra internals,
    which is why ``constraints.txt`` pins hydra-core; ``tests/core/test_config_guard.py``
    checks both what passes and what is refused.
    """
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path, get_args_parser
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.config_search_path import SearchPathQuery
    from hydra.errors import HydraException
    from hydra.types import RunMode
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    args = get_args_parser().parse_args(argv)
    if args.help or args.hydra_help or args.cfg or args.info or args.shell_completion:
        return
    search_path = create_config_search_path(CONFIG_MODULE)
    if args.config_dir is not None:
        d = os.path.abspath(args.config_dir)
        if not os.path.isdir(d):
            raise ConfigError(f"--config-dir {args.config_dir!r}: no such folder")
        search_path.prepend(provider="command-line", path=f"file://{d}",
                            anchor=SearchPathQuery(provider="schema"))
    config_name = args.config_name or CONFIG_NAME
    overrides = list(args.overrides)
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except HydraException as exc:
        raise ConfigError(f"cannot read the command line: {_one_line(exc)}") from None
    loader = ConfigLoaderImpl(config_search_path=search_path)
    try:
        _, repo = loader._parse_overrides_and_create_caching_repo(config_name, overrides)
        _check_group_options(parsed, repo)
        hydra = Hydra(task_name="propcover", config_loader=loader)
        mode = RunMode.MULTIRUN if args.multirun else (hydra.get_mode(config_name, overrides) or RunMode.RUN)
        if mode == RunMode.RUN and any(o.is_sweep_override() for o in parsed):
            sweep = next(o.input_line for o in parsed if o.is_sweep_override())
            raise ConfigError(f"{sweep}: a list of values is a sweep; run it with `propcover run -m ...`")
        cfg = hydra.compose_config(config_name, overrides, run_mode=mode, with_log_configuration=False)
    except ConfigError:
        raise
    except (HydraException, OmegaConfBaseException, ValueError, KeyError) as exc:
        raise ConfigError(f"the config does not compose: {_one_line(exc)}") from None
    check_hydra_config(OmegaConf.to_container(cfg.hydra, resolve=False), repo)  # type: ignore[arg-type]
    check_no_targets(OmegaConf.to_container(cfg, resolve=False))  # type: ignore[arg-type]
