"""The pipeline DAG: nodes, their plugins and port wiring, validated before anything runs.

A pipeline is declared in ``configs/pipeline/<name>.yaml``::

    nodes:
      samples:  {family: sampler, inputs: {surfaces: scene.surfaces}}
      clusters: {family: clusterer, inputs: {samples: samples.samples, adjacency: connectivity.adjacency}}
      guide:    {family: gtsp, config: gtsp, inputs: {instance: hl_graph.instance}}

Each node takes its plugin and params from the top-level config key named by ``config``
(default: its family), e.g. ``sampler: {plugin: isoline, spacing_m: 0.05}``. Validation
reports, with the node and port: unknown plugins, unknown params, missing or extra input
ports, wiring to an unknown node or output port, type mismatches, and cycles.
"""
from __future__ import annotations

import graphlib
from dataclasses import dataclass, field
from typing import Any

from propcover.core.errors import ConfigError, PipelineError, PropcoverError
from propcover.core.params import build_params, semantic_params
from propcover.core.registry import REGISTRY, Registry
from propcover.core.stage import Stage

PLUGIN_KEY = "plugin"
TARGET_KEY = "_target_"


@dataclass
class Node:
    """One resolved node: its stage class, params and where each input comes from."""

    name: str
    family: str
    config_key: str
    stage_cls: type[Stage]
    params: Any
    inputs: dict[str, tuple[str, str]]  # port -> (upstream node, upstream port)

    @property
    def plugin(self) -> str:
        return f"{self.stage_cls.family}/{self.stage_cls.name}"

    def semantic_params(self) -> dict[str, Any]:
        return semantic_params(self.params)


@dataclass
class Pipeline:
    nodes: dict[str, Node]
    order: list[str]
    missing: dict[str, str] = field(default_factory=dict)  # node -> why it has no plugin

    def upstream_closure(self, target: str) -> list[str]:
        """``target`` and everything it needs, in run order."""
        if target not in self.nodes:
            raise PipelineError(f"until={target!r} is not a node of this pipeline; nodes: {self.order}")
        need: set[str] = set()
        stack = [target]
        while stack:
            n = stack.pop()
            if n in need:
                continue
            need.add(n)
            stack.extend(src for src, _ in self.nodes[n].inputs.values())
        return [n for n in self.order if n in need]


def _plugin_name(family: str, node: str, section: Any) -> str:
    if not isinstance(section, dict):
        raise ConfigError(f"node {node!r}: the config of family {family!r} is missing or not a mapping")
    name = section.get(PLUGIN_KEY)
    if TARGET_KEY in section:
        raise ConfigError(
            f"node {node!r}: {family}.{TARGET_KEY} = {section[TARGET_KEY]!r}: a config may not name Python to run "
            f"(`{TARGET_KEY}` is an import path Hydra would call); configs select plugins by their registered "
            f"name, `{PLUGIN_KEY}: <name>` (see `propcover plugins`)")
    if name is None:
        raise ConfigError(f"node {node!r}: config for {family!r} names no plugin (set `{PLUGIN_KEY}: <name>`)")
    if not isinstance(name, str):
        raise ConfigError(f"node {node!r}: plugin name {name!r} is not a string")
    short = name.split("/", 1)[1] if name.startswith(f"{family}/") else name
    if any(c in short for c in ".:/"):
        raise ConfigError(
            f"node {node!r}: {name!r} looks like an import path; configs select plugins by their "
            f"registered name only (see `propcover plugins`)"
        )
    return short


def build_pipeline(spec: dict[str, Any], cfg: dict[str, Any], registry: Registry = REGISTRY,
                   skip_missing: bool = False, origins: dict[str, str] | None = None) -> Pipeline:
    """Resolve and validate a pipeline declaration against the registry and the config.

    ``origins`` maps interpolated keys to the keys the user set (``ik.tau_p_m`` →
    ``paper.tau_p_m``, see ``config_guard.interpolation_origins``) so errors name those.
    """
    raw_nodes = spec.get("nodes") if isinstance(spec, dict) else None
    if not isinstance(raw_nodes, dict) or not raw_nodes:
        raise PipelineError("the pipeline declares no nodes (expected `pipeline.nodes: {name: {family: ...}}`)")

    nodes: dict[str, Node] = {}
    missing: dict[str, str] = {}
    for name, decl in raw_nodes.items():
        if not isinstance(decl, dict) or "family" not in decl:
            raise PipelineError(f"node {name!r}: needs `family: <stage family>`")
        family = decl["family"]
        key = decl.get("config", family)
        section = cfg.get(key)
        if skip_missing and family not in registry.families():
            missing[name] = f"no {family!r} plugin is registered yet"
            continue
        plugin = _plugin_name(family, name, section)
        try:
            cls = registry.get(family, plugin)
        except PropcoverError as exc:
            raise type(exc)(f"node {name!r}: {exc}") from None
        if not issubclass(cls, Stage):
            raise PipelineError(f"node {name!r}: family {family!r} holds components (parts of stages, such as "
                                f"lift-off planners), not stages; a node needs a stage family")
        values = {k: v for k, v in section.items() if k != PLUGIN_KEY}
        params = build_params(cls.Params, values, f"{key}", origins=origins)
        inputs: dict[str, tuple[str, str]] = {}
        for port, src in (decl.get("inputs") or {}).items():
            if not isinstance(src, str) or src.count(".") != 1:
                raise PipelineError(f"node {name!r} input {port!r}: {src!r} is not `<node>.<port>`")
            up, up_port = src.split(".")
            inputs[port] = (up, up_port)
        nodes[name] = Node(name, family, key, cls, params, inputs)

    # Nodes whose inputs come from a missing node are missing too (skip mode only).
    changed = True
    while skip_missing and changed:
        changed = False
        for name, node in list(nodes.items()):
            gone = [up for up, _ in node.inputs.values() if up in missing]
            if gone:
                missing[name] = f"needs {gone[0]!r}, which is missing"
                del nodes[name]
                changed = True

    for name, node in nodes.items():
        declared = node.stage_cls.inputs
        wired = set(node.inputs)
        for port in sorted(set(declared) - wired):
            raise PipelineError(f"node {name!r} ({node.plugin}): input port {port!r} is not connected")
        for port in sorted(wired - set(declared)):
            raise PipelineError(
                f"node {name!r} ({node.plugin}): has no input port {port!r}; its ports are {sorted(declared)}"
            )
        for port, (up, up_port) in node.inputs.items():
            if up not in nodes:
                raise PipelineError(f"node {name!r} input {port!r}: upstream node {up!r} does not exist")
            outs = nodes[up].stage_cls.outputs
            if up_port not in outs:
                raise PipelineError(
                    f"node {name!r} input {port!r}: node {up!r} has no output port {up_port!r}; "
                    f"its outputs are {sorted(outs)}"
                )
            want, have = declared[port], outs[up_port]
            if not (isinstance(have, type) and isinstance(want, type) and issubclass(have, want)):
                raise PipelineError(
                    f"node {name!r} input {port!r} expects {getattr(want, '__name__', want)}, but "
                    f"{up}.{up_port} gives {getattr(have, '__name__', have)}"
                )

    ts: graphlib.TopologicalSorter[str] = graphlib.TopologicalSorter()
    for name, node in nodes.items():
        ts.add(name, *(up for up, _ in node.inputs.values()))
    try:
        order = list(ts.static_order())
    except graphlib.CycleError as exc:
        cycle = exc.args[1]
        raise PipelineError(f"the pipeline has a cycle: {' -> '.join(cycle)}") from None
    return Pipeline(nodes=nodes, order=order, missing=missing)
