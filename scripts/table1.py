"""Print the paper's Table I for our sweeps, beside the paper's figures.

    .venv/bin/propcover run -m +experiment=test1a hydra.sweep.dir=runs/test1a   (and test1b, test2)
    .venv/bin/python scripts/table1.py runs/test1a runs/test1b runs/test2

Each column is mean ± std over the successful (verified) jobs of one sweep; computation
time is the run's wall time from run.json (stages shared between jobs are cache hits).
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

PAPER = {  # Table I of the paper (mean ± std over 10 rudder angles, Intel i9 3.2 GHz)
    "test1a": ["7.6 ± 1.1", "0.5 ± 0.1", "31 ± 3", "867 ± 11", "129 ± 7 / 148", "602 ± 15"],
    "test1b": ["8.5 ± 2.5", "0.5 ± 0.1", "167 ± 4", "1710 ± 17", "196 ± 15 / 227", "996 ± 16"],
    "test2": ["27.1 ± 2.7", "0.4 ± 0.1", "312 ± 7", "6601 ± 25", "364 ± 21 / 442", "4311 ± 40"],
}
ROWS = ["tool path length [m]", "min. dist. to obstacles [cm]", "# sharp turns (> 30°)", "trajectory time [s]",
        "# covered / total points", "computation time [s]"]
EXTRA = ["tool lift-offs", "of which contact length [m]", "jobs (verified / run)", "rudder angles [°]"]


def _ms(vals: list[float], digits: int = 1) -> str:
    if not vals:
        return "–"
    m = sum(vals) / len(vals)
    s = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
    return f"{m:.{digits}f} ± {s:.{digits}f}"


def column(sweep: Path) -> tuple[list[str], list[str]]:
    jobs = sorted(p for p in sweep.iterdir() if (p / "run.json").exists())
    ok, angles = [], []
    for j in jobs:
        run = json.loads((j / "run.json").read_text())
        if run.get("status") != "ok" or not (j / "metrics.json").exists():
            continue
        m = json.loads((j / "metrics.json").read_text())
        m["_seconds"] = run["seconds"]
        ok.append(m)
        cfg = j / ".hydra" / "overrides.yaml"
        if cfg.exists():
            for line in cfg.read_text().splitlines():
                if "rudder_angle_deg=" in line:
                    angles.append(line.split("=", 1)[1].strip())
    g = lambda k: [float(m[k]) for m in ok]  # noqa: E731
    total = sorted({int(m["total_points"]) for m in ok})
    rows = [_ms(g("tool_path_length_m")), _ms(g("min_distance_to_obstacles_cm"), 2), _ms(g("sharp_turns"), 0),
            _ms(g("trajectory_time_s"), 0), f"{_ms(g('covered_points'), 0)} / {'/'.join(map(str, total))}",
            _ms(g("_seconds"), 0)]
    extra = [_ms(g("liftoffs"), 1), _ms(g("tool_path_length_contact_m")), f"{len(ok)} / {len(jobs)}",
             ", ".join(angles)]
    return rows, extra


def main(argv: list[str]) -> int:
    sweeps = [Path(a) for a in argv]
    if not sweeps:
        print(__doc__)
        return 2
    cols = {s.name: column(s) for s in sweeps}
    names = list(cols)
    print("| metric | " + " | ".join(f"{n} (ours) | {n} (paper)" for n in names) + " |")
    print("|---|" + "---|---|" * len(names))
    for i, r in enumerate(ROWS):
        print(f"| {r} | " + " | ".join(f"{cols[n][0][i]} | {PAPER.get(n, ['–'] * 6)[i]}" for n in names) + " |")
    for i, r in enumerate(EXTRA):
        print(f"| {r} | " + " | ".join(f"{cols[n][1][i]} | " for n in names) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
