"""Every config group file names a registered plugin and lists exactly its params."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from propcover.core.params import build_params, params_to_dict
from propcover.core.testing import group_config
from propcover.core.registry import REGISTRY

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
NOT_STAGE_GROUPS = {"pipeline", "experiment", "hydra"}


def _group_family() -> dict[str, str]:
    """{config group: family} of the pipeline nodes that take their params from another group
    (``config:``, e.g. the tour node's ``tour_gtsp``) and of the component params that name
    their own group (``window_gtsp``, gtsp/windowed's inner solver); every other group is its family's."""
    nodes = yaml.safe_load((CONFIGS / "pipeline" / "paper.yaml").read_text())["nodes"]
    out = {d["config"]: d["family"] for d in nodes.values() if "config" in d}
    for cls in REGISTRY.all() + REGISTRY.components():
        for f in dataclasses.fields(cls.Params):
            if f.metadata.get("component") and f.metadata.get("group") != f.metadata["component"]:
                out[f.metadata["group"]] = f.metadata["component"]
    return out


def _group_files():
    for group in sorted(p for p in CONFIGS.iterdir() if p.is_dir() and p.name not in NOT_STAGE_GROUPS
                        and not p.name.startswith("_")):
        for f in sorted(group.glob("*.yaml")):
            yield pytest.param(group.name, f, id=f"{group.name}/{f.stem}")


@pytest.mark.parametrize("group,path", list(_group_files()))
def test_group_file_matches_plugin_params(group, path):
    raw = yaml.safe_load(path.read_text()) or {}
    assert "plugin" in raw or raw.get("defaults"), f"{path} selects no plugin and inherits none"
    family = _group_family().get(group, group)
    doc = group_config(group, path.stem)  # composed by Hydra: ${paper.*} resolved, presets inherited
    cls = REGISTRY.get(family, doc.pop("plugin"))  # a stage or a component (liftoff)
    fields = {f.name for f in dataclasses.fields(cls.Params)}
    assert set(doc) == fields, f"{path}: keys {sorted(set(doc) ^ fields)} differ from {cls.__name__}.Params"
    p = build_params(cls.Params, doc, str(path))
    assert build_params(cls.Params, params_to_dict(p), str(path)) == p


def test_plugins_of_a_family_share_ports():
    by_family: dict[str, list] = {}
    for cls in REGISTRY.all():
        if cls.family.startswith("toy_"):
            continue
        by_family.setdefault(cls.family, []).append(cls)
    for family, classes in by_family.items():
        ref = classes[0]
        for cls in classes[1:]:
            assert set(cls.inputs) == set(ref.inputs), (family, cls.name, ref.name)
            assert {k: v for k, v in cls.outputs.items()} == dict(ref.outputs), (family, cls.name, ref.name)


def _compose(overrides):
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    with initialize_config_module("propcover.configs", version_base=None):
        cfg = compose("config", overrides=overrides)
    return OmegaConf.to_container(cfg, resolve=True)


@pytest.mark.parametrize("overrides", [[], ["scene=bseries_small"], ["sampler=uniform", "gtsp=glns"],
                                       ["timeparam=casadi_nlp", "ik=casadi_ipopt"],
                                       ["+experiment=test1a"], ["+experiment=test1b"], ["+experiment=test2"]],
                         ids=lambda o: " ".join(o) or "default")
def test_default_and_experiment_configs_validate(overrides):
    from propcover.core.dag import build_pipeline

    c = _compose(overrides)
    pipe = build_pipeline(c["pipeline"], c)
    assert not pipe.missing
    assert pipe.order[-3:] == ["report", "simulate", "playback"]
    assert pipe.upstream_closure("playback") == pipe.order


def test_experiments_sweep_ten_rudder_angles():
    import yaml

    for name in ("test1a", "test1b", "test2"):
        doc = yaml.safe_load((CONFIGS / "experiment" / f"{name}.yaml").read_text())
        angles = [float(a) for a in doc["hydra"]["sweeper"]["params"]["scene.rudder_angle_deg"].split(",")]
        assert len(angles) == 10 and min(angles) == -30 and max(angles) == 30
        steps = [b - a for a, b in zip(angles, angles[1:])]
        assert max(steps) - min(steps) < 0.01  # equally spaced


def test_paper_parameters_have_one_place():
    c = _compose(["paper.tau_p_m=0.004", "paper.n_lin=3"])
    for fam in ("ik", "verify", "connector"):
        assert c[fam]["tau_p_m"] == 0.004 and c[fam]["tau_o"] == c["paper"]["tau_o"], fam
    assert c["hl_graph"]["connector"] == c["ll_graph"]["connector"] == c["connector"]  # configured once
    assert c["connector"]["n_lin"] == 3
    assert c["ik"]["m_sam"] == c["paper"]["m_sam"] and c["hl_graph"]["tau_c_m"] == c["paper"]["tau_c_m"]


LIFTOFF_NODES = ("hl_graph", "ll_graph", "path")  # the stages that plan lift-offs


def _node_params(overrides):
    from propcover.core.dag import build_pipeline
    from propcover.core.params import semantic_params

    c = _compose(overrides)
    pipe = build_pipeline(c["pipeline"], c)
    return {n: semantic_params(node.params) for n, node in pipe.nodes.items()}


def test_the_liftoff_group_sets_the_planner_of_every_stage_that_plans_lift_offs():
    """``liftoff=straight_shortcut`` (and ``liftoff.<param>``) change exactly those stages' keyed
    params; ``hl_graph.planner={plugin: ...}`` overrides one stage only."""
    base = _node_params([])
    for n in LIFTOFF_NODES:
        assert base[n]["planner"]["plugin"] == "ompl_rrt_connect" and base[n]["planner"]["max_states_checked"] > 0
        assert "safety_time_s" not in base[n]["planner"]  # not semantic: not in the key
    for overrides in (["liftoff=straight_shortcut"], ["liftoff.seed=3"]):
        other = _node_params(overrides)
        changed = {n for n in base if other[n] != base[n]}
        assert changed == set(LIFTOFF_NODES), (overrides, changed)
    one = _node_params(["hl_graph.planner={plugin: straight_shortcut}"])
    assert one["hl_graph"]["planner"]["plugin"] == "straight_shortcut"
    assert {n for n in base if one[n] != base[n]} == {"hl_graph"}


def test_a_component_param_is_checked_by_the_component():
    from propcover.core.dag import build_pipeline
    from propcover.core.errors import ConfigError, RegistryError

    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    from propcover.core.config_guard import interpolation_origins

    with initialize_config_module("propcover.configs", version_base=None):
        cfg = compose("config", overrides=["liftoff.max_states_checked=0"])
    c = OmegaConf.to_container(cfg, resolve=True)
    origins = interpolation_origins(OmegaConf.to_container(cfg, resolve=False))
    with pytest.raises(ConfigError, match=r"^liftoff.max_states_checked = 0 is out of range"):  # the key the user set
        build_pipeline(c["pipeline"], c, origins=origins)
    c = _compose(["hl_graph.planner={plugin: bitstar}"])
    with pytest.raises(RegistryError, match="unknown liftoff plugin 'bitstar'"):
        build_pipeline(c["pipeline"], c)


def test_config_files_are_generated_from_the_dataclasses():
    """One source for params: every plugin's config file is what `make configs` writes from its
    dataclass (so a YAML value cannot differ from its default), and a linked param's default is
    the value configs/config.yaml gives the key it links to."""
    from propcover.core import configgen

    assert configgen.differing() == [], "run `make configs`"
    paper = yaml.safe_load((CONFIGS / "config.yaml").read_text())
    for cls in REGISTRY.all() + REGISTRY.components():
        for f in dataclasses.fields(cls.Params):
            link = f.metadata.get("link")
            if link:
                section, key = link.split(".")
                assert paper[section][key] == f.default, (cls.__name__, f.name, link)


def test_a_changed_default_makes_the_generated_file_differ(tmp_path):
    """The check can fail: a config file that says something else than its dataclass is named."""
    import shutil

    from propcover.core import configgen

    root = tmp_path / "configs"
    shutil.copytree(CONFIGS, root)
    p = root / "sampler" / "isoline.yaml"
    p.write_text(p.read_text().replace("spacing_m: 0.05", "spacing_m: 0.04"))
    assert configgen.differing(root) == [p]
