"""Fixtures for the framework tests: the toy plugins and a helper to call the CLI."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import toy_plugins  # noqa: E402,F401  (registers the toy stages in this process)

TOY_ARGS = [f"hydra.searchpath=[file://{HERE / 'configs'}]", "pipeline=toy",
            "+toy_source=random", "+toy_square=square", "+toy_sum=sum"]


def cli(*args: str, cwd: Path, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run `propcover ARGS` in a subprocess with the toy plugins importable."""
    e = dict(os.environ)
    e["PYTHONPATH"] = str(HERE) + os.pathsep + e.get("PYTHONPATH", "")
    e["PROPCOVER_PLUGIN_MODULES"] = "toy_plugins"
    e.pop("PROPCOVER_CACHE", None)
    e.update(env or {})
    exe = Path(sys.executable).parent / "propcover"
    return subprocess.run([str(exe), *args], cwd=cwd, env=e, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def toy_cli(tmp_path):
    def run(*args: str, run_dir: str = "r", **kw) -> subprocess.CompletedProcess:
        return cli("run", *TOY_ARGS, f"cache.root={tmp_path / 'cache'}", f"hydra.run.dir={tmp_path / run_dir}",
                   *args, cwd=tmp_path, **kw)
    return run
