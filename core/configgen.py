"""One source for params: the config group files are generated from the params dataclasses.

For every registered plugin (stage or component) whose family has a config group folder,
``configs/<family>/<plugin>.yaml`` is written from its ``Params`` dataclass: ``plugin:
<name>``, then every param with its default and its help text as the comment. Two kinds of
value are not the default itself:

* a component param (``params.component``) is written ``${<group>}``: the component's own
  group (its family's, unless the param names another), so one config serves every stage
  that uses it;
* a param declared with ``link="paper.tau_p_m"`` is written ``${paper.tau_p_m}``: one value
  in ``configs/config.yaml`` for several groups (its default must equal that value).

Other files in a group (presets such as ``scene/bseries_small.yaml``) are written by hand:
they inherit the plugin's file through their defaults list and set only what differs.

    python -m propcover.core.configgen            # write the files (make configs)
    python -m propcover.core.configgen --check    # exit 1 and name every file that differs
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import yaml

from propcover.core.component import ComponentSpec

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
NOTE = "generated from {where} by `make configs`: edit the dataclass, not this file"


def _value(v: Any) -> str:
    """A YAML flow-style literal that reads back as ``v`` (floats keep a '.' before any exponent,
    which YAML 1.1 needs to read them as numbers)."""
    if isinstance(v, bool) or v is None:
        return yaml.safe_dump(v).split("\n")[0]
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"non-finite default {v!r} cannot be a config value")
        s = repr(v)
        if "e" in s and "." not in s.split("e")[0]:
            m, e = s.split("e")
            s = f"{m}.0e{e}"
        return s
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return yaml.safe_dump(v, default_style=None).split("\n")[0] if v else "''"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(f"default {v!r} of type {type(v).__name__} has no config form")


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    raise ValueError(f"param {f.name!r} has no default: a generated config needs one")


def _header(cls: type) -> list[str]:
    """The file's comment header: the plugin's docstring (first paragraph) and where it is made."""
    doc = (cls.__doc__ or cls.description or "").strip().split("\n\n")[0]
    lines = [f"{cls.family}/{cls.name}: " + " ".join(doc.split())] if doc else [f"{cls.family}/{cls.name}"]
    for klass in cls.Params.__mro__:  # the first docstring written by hand (a dataclass makes one up)
        params_doc = (klass.__dict__.get("__doc__") or "").strip()
        if params_doc and not params_doc.startswith(klass.__name__ + "("):
            lines += [ln.strip() for ln in params_doc.split("\n")]
            break
    where = f"{cls.Params.__module__}.{cls.Params.__qualname__}"
    return [*(("# " + ln).rstrip() for ln in lines), "# " + NOTE.format(where=where)]


def plugin_yaml(cls: type) -> str:
    """The config file text of a plugin, from its params dataclass."""
    out = _header(cls) + [f"plugin: {cls.name}"]
    for f in dataclasses.fields(cls.Params):
        family = f.metadata.get("component")
        link = f.metadata.get("link")
        if family is not None:
            value = "${" + f.metadata.get("group", family) + "}"
        elif link is not None:
            value = "${" + link + "}"
        else:
            d = _default(f)
            value = _value(d.plugin if isinstance(d, ComponentSpec) else d)
        help_ = " ".join(str(f.metadata.get("help", "")).split())
        out.append(f"{f.name}: {value}" + (f"  # {help_}" if help_ else ""))
    return "\n".join(out) + "\n"


def generated_files(root: Path = CONFIGS) -> dict[Path, str]:
    """{path: text} of every plugin's config file, for the families that have a group folder."""
    from propcover.core.registry import REGISTRY

    out = {}
    for cls in REGISTRY.all() + REGISTRY.components():
        folder = root / cls.family
        if folder.is_dir():
            out[folder / f"{cls.name}.yaml"] = plugin_yaml(cls)
    return out


def differing(root: Path = CONFIGS) -> list[Path]:
    """The generated files whose committed text differs (or that are missing)."""
    return [p for p, text in generated_files(root).items() if not p.is_file() or p.read_text() != text]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="write (or check) configs/<family>/<plugin>.yaml from the dataclasses")
    ap.add_argument("--check", action="store_true", help="only name the files that differ (exit 1 if any)")
    a = ap.parse_args(argv)
    if a.check:
        bad = differing()
        for p in bad:
            print(f"{p.relative_to(CONFIGS.parent)} differs from its params dataclass: run `make configs`")
        return 1 if bad else 0
    for p, text in generated_files().items():
        if not p.is_file() or p.read_text() != text:
            p.write_text(text)
            print(f"wrote {p.relative_to(CONFIGS.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
