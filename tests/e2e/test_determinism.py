"""Same inputs, same plan (issue #20): two cold runs of the small scene on separate caches,
the second with the other core saturated by a busy loop, give byte-identical outputs at
every node (the content digests in run.json). Slow: two full runs.

Every randomised or budgeted step stops on a count (states checked, trials, iterations)
and seeds from the params and the ids of its inputs; the wall clock is only a safety net
that fails the node. A step that still stopped on the clock, or seeded from process state,
would show here as a node whose digests differ between the quiet and the loaded run.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow


def _cold_run(root: Path) -> tuple[dict, float]:
    exe = Path(sys.executable).parent / "propcover"
    env = {k: v for k, v in os.environ.items() if k != "PROPCOVER_CACHE"}
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), "run", "scene=bseries_small", f"hydra.run.dir={root / 'run'}",
                        f"cache.root={root / 'cache'}", "record=false", "progress=false"],
                       cwd=root.parent, env=env, capture_output=True, text=True, timeout=1800)
    seconds = time.perf_counter() - t0
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads((root / "run" / "run.json").read_text())
    assert doc["status"] == "ok"
    assert not any(n["hit"] for n in doc["nodes"].values()), "a cold run on an empty cache"
    return doc, seconds


@pytest.mark.timeout(3600)
def test_two_cold_runs_one_under_load_give_identical_outputs_at_every_node(tmp_path):
    quiet, t_quiet = _cold_run(tmp_path / "quiet")
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # saturates one of the cores
    try:
        loaded, t_loaded = _cold_run(tmp_path / "loaded")
    finally:
        busy.kill()
        busy.wait()
    assert quiet["order"] == loaded["order"]
    differ = {n: (quiet["nodes"][n]["outputs"], loaded["nodes"][n]["outputs"]) for n in quiet["order"]
              if quiet["nodes"][n]["outputs"] != loaded["nodes"][n]["outputs"]}
    assert not differ, f"outputs differ between the quiet and the loaded run at {sorted(differ)}"
    keys = [n for n in quiet["order"] if quiet["nodes"][n]["key"] != loaded["nodes"][n]["key"]]
    assert not keys, f"cache keys differ at {keys}"
    print(f"\ndeterminism: {len(quiet['order'])} of {len(quiet['order'])} nodes with equal output digests; "
          f"cold runs {t_quiet:.0f} s (quiet) and {t_loaded:.0f} s (one core busy)")
