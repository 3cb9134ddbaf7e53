"""Closed-loop execution of a planned trajectory in MuJoCo (#25): tracking, contact, speed.

    .venv/bin/python bench/bench_simulate.py [RUN_FOLDER] [--currents 0 0.1 0.2] [--controllers pid computed_torque]

With a run folder (a finished ``propcover run``), simulates its trajectory (read from the run's
cache through ``run.json``) once per controller and water current (along the world's x);
without one, plans the small scene (``scene=bseries_small``) first. Prints one row per case:
real-time factor (simulated s per wall s on this machine), tool position error RMS / max,
share of the contact time with the cleaning face on the blade, mean normal force, the area
swept in simulation against the plan's ``area_coverage``, robot–scene contacts, peak thrust and
joint effort over their limits. Exits 1 if a case in still water misses the targets of #25
(no robot–scene contact, face on the blade ≥ 90 % of contact time, tool RMS ≤ 1 cm).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def load_run(run: Path) -> dict:
    """The run's cached outputs of scene, robot, trajectory and report ({"node.port": artifact})."""
    from propcover.core.cache import Cache
    from propcover.core.registry import REGISTRY

    REGISTRY.load()
    doc = json.loads((run / "run.json").read_text())
    cache = Cache(Path(doc["cache_root"]))
    out = {}
    for node in ("scene", "robot", "trajectory", "report"):
        got = cache.get(doc["nodes"][node]["key"])
        if got is None:
            raise SystemExit(f"bench_simulate: the cache {doc['cache_root']} no longer holds {run}'s {node!r}")
        out.update({f"{node}.{k}": v for k, v in got[0].items()})
    return out


def plan_small(tmp: Path) -> Path:
    exe = Path(sys.executable).with_name("propcover")
    run = tmp / "run"
    p = subprocess.run([str(exe), "run", "scene=bseries_small", f"hydra.run.dir={run}", f"cache.root={tmp / 'cache'}"],
                       capture_output=True, text=True, env={k: v for k, v in os.environ.items() if k != "PROPCOVER_CACHE"})
    if p.returncode != 0:
        sys.stderr.write(p.stderr[-3000:])
        raise SystemExit("bench_simulate: planning the small scene failed")
    return run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", nargs="?", type=Path, help="a finished run folder (default: plan the small scene first)")
    ap.add_argument("--currents", type=float, nargs="+", default=[0.0, 0.1, 0.2], help="water currents along x [m/s]")
    ap.add_argument("--controllers", nargs="+", default=["pid", "computed_torque"])
    ap.add_argument("--duration", type=float, default=0.0, help="simulate only the first this many s (0 = all)")
    a = ap.parse_args(argv)

    from propcover.core.testing import run_stage
    from propcover.plugins.simulate.engine import horizon_s
    from propcover.plugins.simulate.mujoco_sim import MujocoSimulate

    with tempfile.TemporaryDirectory(prefix="propcover-bench-sim-") as tmp:
        run = a.run or plan_small(Path(tmp))
        o = load_run(run)
        planned = o["report.report"].metrics.get("area_coverage")
        inputs = {"trajectory": o["trajectory.trajectory"], "robot": o["robot.robot"], "surfaces": o["scene.surfaces"],
                  "obstacles": o["scene.obstacles"], "report": o["report.report"]}
        T = horizon_s(o["trajectory.trajectory"].duration_s, a.duration)
        print(f"run {run}: trajectory {T:.1f} s simulated, planned area coverage "
              f"{'–' if planned is None else f'{100 * planned:.1f} %'}")
        head = ("controller", "current m/s", "RTF ×", "tool RMS cm", "tool max cm", "face on blade %", "force N",
                "swept %", "robot contacts", "thrust/limit", "effort/limit", "saturated %")
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        missed = []
        for controller in a.controllers:
            for current in a.currents:
                t0 = time.perf_counter()
                sim = run_stage(MujocoSimulate, {"controller": controller, "current_m_s": [current, 0.0, 0.0],
                                                 "duration_s": a.duration}, inputs)["simulation"]
                wall = time.perf_counter() - t0
                m = sim.metrics
                share = m["sim_contact_time_share"]
                row = (controller, f"{current:.2f}", f"{T / wall:.1f}", f"{m['sim_tool_position_error_rms_cm']:.2f}",
                       f"{m['sim_tool_position_error_max_cm']:.2f}", "–" if share is None else f"{100 * share:.1f}",
                       f"{m['sim_normal_force_mean_n']:.1f}", f"{100 * m['sim_area_coverage']:.1f}",
                       str(m["sim_robot_obstacle_contacts"]), f"{m['sim_peak_thrust_ratio']:.2f}",
                       f"{m['sim_peak_joint_effort_ratio']:.2f}", f"{100 * m['sim_saturated_share']:.1f}")
                print("| " + " | ".join(row) + " |", flush=True)
                if current == 0.0 and (m["sim_robot_obstacle_contacts"] or (share is not None and share < 0.9)
                                       or m["sim_tool_position_error_rms_cm"] > 1.0):
                    missed.append(controller)
        print("RTF includes building the model and the swept-area estimate (the stage's whole run).")
        if missed:
            print(f"missed #25's targets in still water: {', '.join(missed)}")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
