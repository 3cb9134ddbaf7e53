"""Test utilities for stage authors: run a stage alone, and the plugin contract suite.

Every plugin's tests subclass :class:`StageContract` (like Hydra's launcher_common_tests)
and set ``stage_cls``, ``params`` (a config mapping) and ``make_inputs()``; the suite checks
determinism, the config round-trip of the params, and that declared output ports are
exactly the produced ones, with the declared artifact types.
"""
from __future__ import annotations

from typing import Any, ClassVar

from propcover.core.artifacts import content_digest
from propcover.core.executors import SerialExecutor
from propcover.core.params import build_params, params_to_dict
from propcover.core.progress import quiet
from propcover.core.stage import Stage, StageContext


def group_config(family: str, name: str, overrides: list[str] | None = None) -> dict[str, Any]:
    """The resolved config section of ``configs/<family>/<name>.yaml``, composed by Hydra
    from the main config (so ``${paper.*}`` interpolations resolve as in a real run)."""
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    with initialize_config_module("propcover.configs", version_base=None):
        cfg = compose("config", overrides=[f"{family}={name}", *(overrides or [])])
    return dict(OmegaConf.to_container(cfg[family], resolve=True))  # type: ignore[arg-type]


def run_stage(stage_cls: type[Stage], params: dict[str, Any] | None, inputs: dict[str, Any],
              executor: Any = None) -> dict[str, Any]:
    """Run one stage outside a pipeline (serial executor, no progress display)."""
    p = build_params(stage_cls.Params, params or {}, f"{stage_cls.family}/{stage_cls.name}")
    ctx = StageContext(node=stage_cls.name, executor=executor or SerialExecutor(), progress=quiet())
    return stage_cls(p).run(inputs, ctx)


class StageContract:
    """Subclass in tests/plugins/<family>/ with the three attributes below."""

    stage_cls: ClassVar[type[Stage]]
    params: ClassVar[dict[str, Any]] = {}

    def make_inputs(self) -> dict[str, Any]:
        raise NotImplementedError

    def _run(self) -> dict[str, Any]:
        return run_stage(self.stage_cls, self.params, self.make_inputs())

    def test_declared_ports_are_produced(self) -> None:
        out = self._run()
        assert set(out) == set(self.stage_cls.outputs), (
            f"{self.stage_cls.family}/{self.stage_cls.name} produced {sorted(out)}, "
            f"declared {sorted(self.stage_cls.outputs)}"
        )
        for port, tp in self.stage_cls.outputs.items():
            assert isinstance(out[port], tp), f"port {port}: {type(out[port]).__name__} is not {tp.__name__}"
        inputs = self.make_inputs()
        assert set(inputs) == set(self.stage_cls.inputs)

    def test_deterministic(self) -> None:
        a = {k: content_digest(v) for k, v in self._run().items()}
        b = {k: content_digest(v) for k, v in self._run().items()}
        assert a == b

    def test_params_round_trip(self) -> None:
        where = f"{self.stage_cls.family}/{self.stage_cls.name}"
        p = build_params(self.stage_cls.Params, self.params, where)
        again = build_params(self.stage_cls.Params, params_to_dict(p), where)
        assert again == p
