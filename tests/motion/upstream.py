"""The real upstream pipeline (scene → ik) from the registered stages and their config files."""
from __future__ import annotations

from typing import Any

from propcover.core.registry import REGISTRY
from propcover.core.testing import group_config, run_stage

def config(family: str, name: str, **overrides: Any) -> tuple[type, dict]:
    """(stage class, params) from configs/<family>/<name>.yaml with overrides."""
    data = group_config(family, name)
    plugin = data.pop("plugin", name)
    data.update(overrides)
    return REGISTRY.get(family, plugin), data


def upstream(scene: str = "bseries_small", scene_overrides: dict | None = None, sampler: str = "isoline",
             ik_overrides: dict | None = None) -> dict[str, Any]:
    """Run scene, robot, collision, samples, connectivity, clusters and ik; return every output."""
    out: dict[str, Any] = {}
    cls, p = config("scene", scene, **(scene_overrides or {}))
    out.update(run_stage(cls, p, {}))
    cls, p = config("robot", "uvms")
    out.update(run_stage(cls, p, {"surfaces": out["surfaces"]}))
    cls, p = config("collision", "sdf_grid")
    out.update(run_stage(cls, p, {"obstacles": out["obstacles"], "surfaces": out["surfaces"], "robot": out["robot"]}))
    cls, p = config("sampler", sampler)
    out.update(run_stage(cls, p, {"surfaces": out["surfaces"]}))
    cls, p = config("connectivity", "ball_pivoting")
    out.update(run_stage(cls, p, {"samples": out["samples"]}))
    cls, p = config("clusterer", "affinity_propagation")
    out.update(run_stage(cls, p, {"samples": out["samples"], "adjacency": out["adjacency"]}))
    cls, p = config("ik", "batched_dls", **(ik_overrides or {}))
    out.update(run_stage(cls, p, {k: out[k] for k in ("samples", "adjacency", "clusters", "robot", "collision")}))
    return out
