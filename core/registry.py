"""The one plugin registry: built-in plugins, entry points, and explicitly named modules.

* ``@register`` adds a Stage subclass under (family, name); a second, different class
  under the same (family, name) is refused.
* Built-in plugins are the sub-packages of ``propcover.plugins``.
* Third-party packages declare an entry point in the group ``propcover.plugins``
  (value: a module to import; importing it registers its stages).
* ``PROPCOVER_PLUGIN_MODULES=pkg.mod,other.mod`` imports extra modules (for local work
  and tests). Config files can only *name* a registered plugin, never an import path.
"""
from __future__ import annotations

import importlib
import importlib.metadata
import os
import pkgutil
from typing import TypeVar

from propcover.core.component import Component
from propcover.core.errors import RegistryError
from propcover.core.stage import Stage

ENTRY_POINT_GROUP = "propcover.plugins"
ENV_MODULES = "PROPCOVER_PLUGIN_MODULES"
S = TypeVar("S", bound=type)


class Registry:
    """Maps (family, name) to a Stage or a Component class (a family is one or the other)."""

    def __init__(self) -> None:
        self._stages: dict[tuple[str, str], type] = {}
        self._loaded = False

    def register(self, cls: S) -> S:
        for attr in ("family", "name"):
            if not isinstance(getattr(cls, attr, None), str) or not getattr(cls, attr):
                raise RegistryError(f"{cls.__qualname__}: a stage needs a non-empty string `{attr}`")
        if not (issubclass(cls, Stage) or issubclass(cls, Component)):
            raise RegistryError(f"{cls.__qualname__} is neither a propcover Stage nor a Component")
        kind = Stage if issubclass(cls, Stage) else Component
        other = next((c for (f, _), c in self._stages.items() if f == cls.family and not issubclass(c, kind)), None)
        if other is not None:
            raise RegistryError(f"{cls.__qualname__}: family {cls.family!r} already holds "
                                f"{'stages' if kind is Component else 'components'} ({other.__qualname__})")
        key = (cls.family, cls.name)
        old = self._stages.get(key)
        if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
            raise RegistryError(
                f"duplicate plugin {cls.family}/{cls.name}: already registered by "
                f"{old.__module__}.{old.__qualname__}, refused for {cls.__module__}.{cls.__qualname__}"
            )
        self._stages[key] = cls
        return cls

    def unregister(self, family: str, name: str) -> None:
        """Remove a registration (tests only)."""
        self._stages.pop((family, name), None)

    def load(self) -> None:
        """Import built-in plugins, entry points and PROPCOVER_PLUGIN_MODULES once."""
        if self._loaded:
            return
        self._loaded = True
        import propcover.plugins as builtin

        for mod in pkgutil.walk_packages(builtin.__path__, prefix="propcover.plugins."):
            if mod.name.rsplit(".", 1)[-1].startswith("_"):
                continue
            importlib.import_module(mod.name)
        for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            try:
                importlib.import_module(ep.value.split(":")[0])
            except ImportError as exc:
                raise RegistryError(f"entry point {ep.name} = {ep.value!r} of group {ENTRY_POINT_GROUP} "
                                    f"failed to import: {exc}") from None
        for name in filter(None, (m.strip() for m in os.environ.get(ENV_MODULES, "").split(","))):
            try:
                importlib.import_module(name)
            except ImportError as exc:
                raise RegistryError(f"{ENV_MODULES} names {name!r}, which failed to import: {exc}") from None

    def get(self, family: str, name: str) -> type:
        self.load()
        cls = self._stages.get((family, name))
        if cls is None:
            known = sorted(n for f, n in self._stages if f == family)
            if not known:
                fams = sorted({f for f, _ in self._stages})
                raise RegistryError(f"unknown stage family {family!r}; known families: {fams}")
            hint = ""
            if "." in name or ":" in name:
                hint = " (configs select plugins by registered name, never by import path)"
            raise RegistryError(f"unknown {family} plugin {name!r}{hint}; registered {family} plugins: {known}")
        return cls

    def families(self) -> dict[str, list[str]]:
        self.load()
        out: dict[str, list[str]] = {}
        for f, n in sorted(self._stages):
            out.setdefault(f, []).append(n)
        return out

    def all(self) -> list[type[Stage]]:
        """Every registered stage (the pipeline's node plugins)."""
        self.load()
        return [self._stages[k] for k in sorted(self._stages) if issubclass(self._stages[k], Stage)]

    def components(self) -> list[type[Component]]:
        """Every registered component (parts of stages: lift-off planners, ...)."""
        self.load()
        return [self._stages[k] for k in sorted(self._stages) if issubclass(self._stages[k], Component)]


REGISTRY = Registry()
register = REGISTRY.register
