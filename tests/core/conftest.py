"""Fixtures for the framework tests: the toy plugins and a helper to call the CLI."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import toy_plugins  # noqa: E402,F401  (registers the toy stages in this process)

from toy_cli import TOY_ARGS, cli  # noqa: E402


@pytest.fixture
def toy_cli(tmp_path):
    def run(*args: str, run_dir: str = "r", **kw) -> subprocess.CompletedProcess:
        return cli("run", *TOY_ARGS, f"cache.root={tmp_path / 'cache'}", f"hydra.run.dir={tmp_path / run_dir}",
                   *args, cwd=tmp_path, **kw)
    return run
