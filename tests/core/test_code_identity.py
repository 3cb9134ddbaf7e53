"""Automatic code identity: a stage's code digest covers the modules it imports, transitively,
and ignores docstrings, comments and formatting."""
from __future__ import annotations

import sys
import textwrap

import pytest

from propcover.core import hashing
from propcover.core.registry import REGISTRY


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """A package ``pc_toy``: stage_a → helper_b → helper_c (two imports away); stage_d → helper_e."""
    pkg = tmp_path / "pc_toy"
    pkg.mkdir()
    files = {
        "__init__.py": '"""toy package"""\n',
        "stage_a.py": '"""stage A"""\nfrom pc_toy import helper_b\n\n\ndef run():\n    return helper_b.f()\n',
        "helper_b.py": '"""helper B"""\n\n\ndef f():\n    from pc_toy.helper_c import SCALE  # a lazy import counts too\n    return 2 * SCALE\n',
        "helper_c.py": '"""helper C"""\nSCALE = 1.5  # a constant\n',
        "stage_d.py": '"""stage D"""\nfrom . import helper_e\n',
        "helper_e.py": 'X = 1\n',
    }
    for name, src in files.items():
        (pkg / name).write_text(src)
    monkeypatch.syspath_prepend(str(tmp_path))
    hashing.module_code.cache_clear()
    yield pkg
    hashing.module_code.cache_clear()
    for m in [m for m in sys.modules if m.startswith("pc_toy")]:
        del sys.modules[m]


def digests(*modules: str) -> dict[str, dict[str, str]]:
    hashing.module_code.cache_clear()
    return {m: hashing.code_closure(f"pc_toy.{m}", "pc_toy") for m in modules}


def test_closure_follows_imports_two_away_and_lazy_ones(toy):
    c = digests("stage_a", "stage_d")
    assert set(c["stage_a"]) == {"pc_toy", "pc_toy.stage_a", "pc_toy.helper_b", "pc_toy.helper_c"}
    assert set(c["stage_d"]) == {"pc_toy", "pc_toy.stage_d", "pc_toy.helper_e"}


def test_a_docstring_comment_or_formatting_edit_changes_no_digest(toy):
    before = digests("stage_a", "stage_d")
    src = (toy / "helper_c.py").read_text()
    (toy / "helper_c.py").write_text('"""helper C, now with a much longer docstring\n\nover lines."""\n\n\n'
                                     + src.split("\n", 1)[1].replace("# a constant", "# reworded comment")
                                     .replace("SCALE = 1.5", "SCALE  =  1.5"))
    (toy / "helper_b.py").write_text((toy / "helper_b.py").read_text().replace('"""helper B"""', '"""B."""'))
    assert digests("stage_a", "stage_d") == before


def test_one_character_of_a_constant_two_imports_away_invalidates_exactly_its_importers(toy):
    before = digests("stage_a", "stage_d")
    (toy / "helper_c.py").write_text((toy / "helper_c.py").read_text().replace("1.5", "1.6"))
    after = digests("stage_a", "stage_d")
    assert after["stage_a"]["pc_toy.helper_c"] != before["stage_a"]["pc_toy.helper_c"]
    assert after["stage_a"] != before["stage_a"] and after["stage_d"] == before["stage_d"]


def test_real_stages_cover_what_they_build():
    """The issue's drift: verify builds the collision checker and the kinematics; their code is in its key."""
    REGISTRY.load()
    hashing.module_code.cache_clear()
    verify = hashing.code_closure(REGISTRY.get("verify", "default").__module__)
    assert {"propcover.plugins.collision.checker", "propcover.plugins.robot.kinematics",
            "propcover.plugins.verify.exact"} <= set(verify)
    sampler = hashing.code_closure(REGISTRY.get("sampler", "isoline").__module__)
    assert "propcover.plugins.collision.checker" not in sampler
    uvms = hashing.code_closure(REGISTRY.get("robot", "uvms").__module__)
    assert "propcover.plugins.robot.spheres" in uvms
    # digests are stable across calls and differ between stages with different code
    a = hashing.source_digest(REGISTRY.get("verify", "default"))
    assert a == hashing.source_digest(REGISTRY.get("verify", "default"))
    assert a != hashing.source_digest(REGISTRY.get("sampler", "isoline"))


def test_code_memo_gives_the_parsed_digests_and_follows_every_edit(toy, tmp_path):
    """hashing.CodeMemo spares the parsing, never the answer: the same digests with and without it,
    a one-character edit is seen at once, and a memo file that is not one is ignored."""
    plain = digests("stage_a", "stage_d")
    path = tmp_path / "memo" / "code_memo.json"
    for _ in range(2):  # fill it, then read it
        memo = hashing.CodeMemo(path)
        hashing.use_code_memo(memo)
        try:
            assert digests("stage_a", "stage_d") == plain
        finally:
            hashing.use_code_memo(None)
        memo.save()
    assert len(hashing.CodeMemo(path).known) == 6
    (toy / "helper_c.py").write_text((toy / "helper_c.py").read_text().replace("1.5", "1.6"))
    memo = hashing.CodeMemo(path)
    hashing.use_code_memo(memo)
    try:
        edited = digests("stage_a", "stage_d")
    finally:
        hashing.use_code_memo(None)
    memo.save()
    assert edited == digests("stage_a", "stage_d") and edited["stage_a"] != plain["stage_a"]
    assert len(hashing.CodeMemo(path).known) == 6  # the old helper_c entry is gone with its source
    path.write_text('{"schema": 1, "modules": {"x": 3}')  # torn
    assert hashing.CodeMemo(path).known == {}
