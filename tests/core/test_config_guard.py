"""core/config_guard: what a config may name, checked before Hydra runs anything (issue #20)."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from propcover.core.config_guard import (SHIPPED_CALLBACKS, check_app_config, check_command_line,
                                         interpolation_origins, user_key)
from propcover.core.errors import ConfigError
from propcover.core.params import build_params, param

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "config.yaml"


def test_shipped_callbacks_are_the_ones_config_yaml_declares():
    callbacks = yaml.safe_load(CONFIG.read_text())["hydra"]["callbacks"]
    assert {name: cb["_target_"] for name, cb in callbacks.items()} == SHIPPED_CALLBACKS


@pytest.mark.parametrize("argv", [[], ["-m", "+experiment=test1a"],
                                  ["-m", "+experiment=test2", "hydra/launcher=joblib"],
                                  ["-m", "scene.rudder_angle_deg=-30,0,30", "hydra/launcher=propcover_ray"],
                                  ["sampler=uniform", "gtsp=glns", "until=samples"], ["--help"], ["--cfg", "job"]])
def test_what_we_ship_passes(argv):
    check_command_line(argv)


@pytest.mark.parametrize("argv,pattern", [
    (["gtsp=nonexistent"], r"config group 'gtsp' has no option 'nonexistent'; available: glns, lkh_noon_bean"),
    (["-m", "sampler=isoline,nope"], r"config group 'sampler' has no option 'nope'"),
    (["hydra/launcher=nope", "-m"], r"config group 'hydra/launcher' has no option 'nope'"),
    (["+hydra.callbacks.log._target_=hydra.experimental.callbacks.LogJobReturnCallback"], r"hydra\.callbacks\.log"),
    (["hydra.callbacks.sweep_status._target_=os.system"],
     r"hydra\.callbacks\.sweep_status \(_target_ = 'os\.system'\)"),
    (["hydra.sweeper._target_=builtins.exec"], r"hydra\.sweeper\._target_ = 'builtins\.exec'"),
    (["hydra.job_logging.handlers.console.class=logging.os.system"], r"the logging config may only name"),
    (["+scene.extra._target_=os.system"], r"scene\.extra\._target_ = 'os\.system'"),
    (["a=b=c"], r"cannot read the command line"),
])
def test_what_would_run_code_or_fail_in_hydra_is_one_config_error(argv, pattern):
    with pytest.raises(ConfigError, match=pattern):
        check_command_line(argv)


def test_interpolation_origins_follow_chains_to_the_users_key():
    raw = {"paper": {"tau": 0.1}, "ik": {"tau": "${paper.tau}", "x": "a ${paper.tau}"}, "v": {"tau": "${ik.tau}"}}
    assert interpolation_origins(raw) == {"ik.tau": "paper.tau", "v.tau": "paper.tau"}
    assert user_key("v.tau", interpolation_origins(raw)) == "paper.tau (used as v.tau)"
    assert user_key("paper.tau", interpolation_origins(raw)) == "paper.tau"


def test_app_config_refuses_targets_and_non_finite_values_anywhere():
    with pytest.raises(ConfigError, match=r"scene\.surfaces\[0\]\._target_ = 'os\.system'"):
        check_app_config({"scene": {"surfaces": [{"_target_": "os.system"}]}})
    with pytest.raises(ConfigError, match=r"^executor\.workers = inf is not a finite number$"):
        check_app_config({"executor": {"workers": float("inf")}})
    with pytest.raises(ConfigError, match=r"^paper\.t \(used as ik\.t\) = nan is not a finite number$"):
        check_app_config({"ik": {"t": float("nan")}}, {"ik.t": "paper.t"})
    check_app_config({"hydra": {"callbacks": {"x": {"_target_": "os.system"}}}})  # hydra: check_hydra_config's job


def test_build_params_refuses_non_finite_anywhere_and_names_the_origin():
    from dataclasses import dataclass, field

    @dataclass
    class P:
        x: float = param(1.0, gt=0.0)
        xs: list[float] = param([1.0])
        spec: dict = field(default_factory=dict)

    with pytest.raises(ConfigError, match=r"^g\.x = inf is not a finite number$"):
        build_params(P, {"x": float("inf")}, "g")
    with pytest.raises(ConfigError, match=r"^g\.xs\[1\] = nan is not a finite number$"):
        build_params(P, {"xs": [1.0, float("nan")]}, "g")
    with pytest.raises(ConfigError, match=r"^g\.spec\.a\[0\]\.r = -inf is not a finite number$"):
        build_params(P, {"spec": {"a": [{"r": float("-inf")}]}}, "g")
    with pytest.raises(ConfigError, match=r"^paper\.x \(used as g\.x\) = -1\.0 is out of range"):
        build_params(P, {"x": -1.0}, "g", origins={"g.x": "paper.x"})
