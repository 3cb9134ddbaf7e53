"""Helpers shared by the bench scripts (imported as a sibling: they run as ``python bench/X.py``)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")


def best_wall(fn: Callable[[], T], repeat: int) -> tuple[T, float]:
    """(last result, best wall time [s] of ``repeat`` calls of ``fn``)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best


def propcover_run(args: list[str], cache: Path, out: Path) -> tuple[dict, float]:
    """``propcover run ARGS hydra.run.dir=OUT`` with ``$PROPCOVER_CACHE`` = ``cache`` → (run.json,
    process wall seconds); exits with the run's stderr when it fails (a non-zero exit, or
    run.json not ok)."""
    exe = Path(sys.executable).with_name("propcover")
    cmd = [str(exe), "run", *args, f"hydra.run.dir={out}"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, PROPCOVER_CACHE=str(cache)))
    wall = time.perf_counter() - t0
    doc = json.loads((out / "run.json").read_text()) if (out / "run.json").exists() else {}
    if p.returncode != 0 or doc.get("status") != "ok":
        sys.stderr.write(p.stderr[-3000:])
        raise SystemExit(f"{Path(sys.argv[0]).stem}: `propcover run {' '.join(args)}` failed (exit {p.returncode}); "
                         "see above")
    return doc, wall
