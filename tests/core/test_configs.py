"""Every config group file names a registered plugin and lists exactly its params."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from propcover.core.params import build_params, params_to_dict
from propcover.core.registry import REGISTRY

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
NOT_STAGE_GROUPS = {"pipeline", "experiment", "hydra", "liftoff"}  # liftoff: a library plugin family


def _group_files():
    for group in sorted(p for p in CONFIGS.iterdir() if p.is_dir() and p.name not in NOT_STAGE_GROUPS
                        and not p.name.startswith("_")):
        for f in sorted(group.glob("*.yaml")):
            yield pytest.param(group.name, f, id=f"{group.name}/{f.stem}")


@pytest.mark.parametrize("family,path", list(_group_files()))
def test_group_file_matches_plugin_params(family, path):
    doc = yaml.safe_load(path.read_text()) or {}
    doc.pop("defaults", None)
    assert "plugin" in doc, f"{path} selects no plugin"
    cls = REGISTRY.get(family, doc.pop("plugin"))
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
