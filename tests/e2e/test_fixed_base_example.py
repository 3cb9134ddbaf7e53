"""The shipped fixed-base example (docs/examples.md) runs from one command and verifies, with
self-collision checked exactly and no vehicle clearance (2e) applied to the arm."""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_ur5_wok_example_plans_and_verifies(tmp_path):
    exe = Path(sys.executable).parent / "propcover"
    env = {k: v for k, v in os.environ.items() if k not in ("PROPCOVER_CACHE", "PROPCOVER_PLUGIN_MODULES")}
    run = tmp_path / "run"
    p = subprocess.run([str(exe), "run", "+experiment=ur5_wok", f"cache.root={tmp_path / 'cache'}",
                        f"hydra.run.dir={run}"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    m = json.loads((run / "metrics.json").read_text())
    assert m["verified"] is True
    assert m["covered_points"] == m["total_points"] == 71
    assert m["lift_offs"] == 0
    assert m["min_self_distance_cm"] > 0
    assert m["min_obstacle_distance_cm"] is None  # the scene has no obstacle mesh, only the wok and a table
    checks = {c["name"]: c for c in json.loads((run / "verification.json").read_text())["checks"]}
    assert checks["self_collision"]["passed"] and "(" in checks["self_collision"]["where"]
    assert "clearance" not in checks or checks["clearance"]["samples"] == 0
    # the folder holds the C-space path with its surface point ids, and the skipped self pairs
    rows = list(csv.DictReader(open(run / "path.csv")))
    assert {int(r["point_id"]) for r in rows if int(r["point_id"]) >= 0} == set(range(71))
    assert rows[0].keys() >= {"segment", "kind", "tool_x", "shoulder_pan_joint", "wrist_3_joint"}
    assert (run / "scene" / "robot.srdf").read_text().startswith("<?xml")
    # the run folder alone passes the exact check script, self-collision included
    s = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_exact_collision.py"), str(run)],
                       capture_output=True, text=True, timeout=600)
    assert s.returncode == 0, s.stdout + s.stderr
    assert "passed" in s.stdout
