"""Components: plugins that are parts of stages, not pipeline nodes (a lift-off planner, the
connector's settings), chosen and keyed once for every stage that uses them.

A component class has ``family``, ``name``, ``version``, ``Params`` and ``description`` like a
stage, registers with the same ``@register`` in the one registry, and shows in ``propcover
plugins``. A stage names one by a param declared with :func:`propcover.core.params.component`;
its config value is the component's config group, interpolated::

    # configs/hl_graph/hierarchical.yaml
    planner: ${liftoff}          # {plugin: ompl_rrt_connect, max_states_checked: 200000, ...}

so ``liftoff=straight_shortcut`` or ``liftoff.seed=3`` changes the planner of every stage that
plans lift-offs, and enters their cache keys (the component's plugin name and semantic
params); ``hl_graph.planner={plugin: straight_shortcut}`` overrides one stage only. In the
stage the param is a :class:`ComponentSpec`; ``spec.build()`` makes the component.

A stage class that sets ``usable_as_component = True`` may be named too: the GTSP backends
(``solver: ${gtsp}`` of hl_graph, ``${tour_gtsp}`` of ll_graph, whose lazy lift-off loops solve with
the solver of the next node; ``spec.build().solve(instance, ctx)``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from propcover.core.params import NoParams


class Component:
    """Base class of components (subclass per family, register each plugin with ``@register``)."""

    family: ClassVar[str]
    name: ClassVar[str]
    version: ClassVar[str] = "1"
    Params: ClassVar[type] = NoParams
    description: ClassVar[str] = ""

    def __init__(self, params: Any | None = None) -> None:
        self.params = params if params is not None else self.Params()


@dataclass(frozen=True)
class ComponentSpec:
    """A resolved component param: its family, plugin name and typed params (picklable)."""

    family: str
    plugin: str
    params: Any

    def build(self) -> Any:
        """The component instance."""
        from propcover.core.registry import REGISTRY

        return REGISTRY.get(self.family, self.plugin)(self.params)
