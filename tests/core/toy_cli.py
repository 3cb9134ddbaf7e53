"""Calling the `propcover` CLI from tests with the toy plugins importable."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent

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
