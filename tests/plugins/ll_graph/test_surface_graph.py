"""The LL surface graph (LLBuilder.surface_graph), cached below the ll_graph node: a change of
β, the tiers or the turn costs reuses it, and the result is the one a fresh build gives."""
from __future__ import annotations

import pytest

from propcover.core.artifacts import content_digest
from propcover.core.cache import Cache
from propcover.core.executors import SerialExecutor
from propcover.core.params import build_params
from propcover.core.progress import quiet
from propcover.core.stage import StageContext
from propcover.plugins.ll_graph.build import LLBuilder
from propcover.plugins.ll_graph.hierarchical import HierarchicalLL

from graphs import LL_PARAMS, common  # noqa: E402


def _run(cache_root, params: dict, inputs: dict) -> dict[str, str]:
    """HierarchicalLL on ``inputs`` with a cache at ``cache_root`` → {port: content digest}."""
    p = build_params(HierarchicalLL.Params, {**LL_PARAMS, **params}, "ll_graph/hierarchical")
    ctx = StageContext(node="ll_graph", executor=SerialExecutor(), progress=quiet(), cache=Cache(cache_root))
    out = HierarchicalLL(p).run(inputs, ctx)
    return {port: content_digest(v) for port, v in out.items()}


@pytest.mark.parametrize("liftoffs", ["all", "lazy"])
def test_a_new_beta_or_turn_cost_reuses_the_surface_graph_and_gives_a_fresh_builds_result(
        tmp_path, monkeypatch, scene, hl_solved, liftoffs):
    _, hl, tour = hl_solved
    inputs = dict(common(scene), hl_tour=tour, hl=hl)
    calls: list[str] = []
    real = LLBuilder.point_edges

    def counting(self):  # the first step of the surface graph: runs only when the item is computed
        calls.append("surface graph")
        return real(self)

    monkeypatch.setattr(LLBuilder, "point_edges", counting)
    first = {"liftoffs": liftoffs, "beta": 10.0}
    later = [{"liftoffs": liftoffs, "beta": 2.5},
             {"liftoffs": liftoffs, "beta": 2.5, "turn_cost": "headings", "f_tier": False, "turn_weight": 5.0}]
    base = _run(tmp_path / "shared", first, inputs)
    assert calls == ["surface graph"]
    for k, params in enumerate(later):
        reused = _run(tmp_path / "shared", params, inputs)
        assert calls == ["surface graph"], "a change of β / turn costs recomputed the surface graph"
        fresh = _run(tmp_path / f"fresh{k}", params, inputs)
        assert fresh == reused, params
        assert reused["instance"] != base["instance"], "β / the turn costs must change the instance"
        calls.pop()
    _run(tmp_path / "shared", {"liftoffs": liftoffs, "beta": 10.0, "max_liftoff_pairs": 3}, inputs)
    assert calls == ["surface graph", "surface graph"], "a graph param must key the surface graph"
