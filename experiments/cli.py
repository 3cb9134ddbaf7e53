"""``propcover report SWEEP_DIR...``, ``propcover pareto SWEEP_DIR...``, ``propcover figure RUN_DIR`` and
``propcover table SWEEP_DIR`` (entry point
``propcover.commands``: the core CLI knows no experiment)."""
from __future__ import annotations

import argparse
from pathlib import Path

from propcover.core.errors import PropcoverError


def cmd_table(args: argparse.Namespace) -> int:
    from propcover.experiments.report import table

    root = Path(args.sweep_dir)
    if not root.is_dir():
        raise PropcoverError(f"{root} is not a folder (give a sweep folder such as runs/multirun/<date>/<time>)")
    print(table(root), end="")
    print(f"(written to {root / 'table.md'} and {root / 'table.csv'})")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from propcover.experiments.report import report

    r = report([Path(d) for d in args.sweep_dirs], out=args.out, markdown=args.markdown, angle_deg=args.angle)
    print(r.markdown, end="")
    for note in r.notes:
        print(note)
    print("written: " + ", ".join(str(f) for f in r.files))
    return 0


def cmd_pareto(args: argparse.Namespace) -> int:
    from propcover.experiments.report import pareto

    xs = tuple(x.strip() for x in args.x.split(",") if x.strip())
    r = pareto([Path(d) for d in args.sweep_dirs], out=args.out, y=args.y, xs=xs)
    print(r.markdown, end="")
    print("written: " + ", ".join(str(f) for f in r.files))
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from propcover.experiments.report import run_figure

    out = args.out or Path(args.run_dir) / "plan.png"
    print(f"written: {run_figure(Path(args.run_dir), out)}")
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``report`` and ``table`` to the CLI's subparsers (each with its handler as ``func``)."""
    p = sub.add_parser("report", help="Table I (mean ± std of verified jobs), Test 1 ratios, Test 2 checks, "
                                      "Fig. 5/6 from sweep folders")
    p.add_argument("sweep_dirs", nargs="+", metavar="SWEEP_DIR", help="sweep folders, e.g. runs/test1a runs/test1b")
    p.add_argument("--out", type=Path, help="folder for table.md, table.csv, jobs.csv and the figures "
                                            "(default: the first sweep's parent)")
    p.add_argument("--markdown", type=Path, help="also write a results page here (e.g. docs/results.md)")
    p.add_argument("--angle", type=float, help="rudder angle of the figures' jobs [deg] (default: nearest 0)")
    p.set_defaults(func=cmd_report)
    p = sub.add_parser("pareto", help="parameter sweeps: one point per setting (its overrides but the rudder "
                                      "angle), sharp turns against tool path and trajectory time, Pareto front")
    p.add_argument("sweep_dirs", nargs="+", metavar="SWEEP_DIR", help="sweep or run folders, e.g. "
                   "runs/beta (from `propcover run -m +experiment=test1a ll_graph.beta=0,5,10,20`)")
    p.add_argument("--out", type=Path, required=True, help="folder for pareto.md and the plot")
    p.add_argument("--y", default="sharp_turns", help="the metric to trade (default: sharp_turns)")
    p.add_argument("--x", default="tool_path_length_m,trajectory_time_s",
                   help="comma-separated cost metrics (default: tool_path_length_m,trajectory_time_s)")
    p.set_defaults(func=cmd_pareto)
    p = sub.add_parser("figure", help="one run's plan in the paper's Fig. 6 style (blades, contact tool path, "
                                      "lift-offs, rudder): any scene")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (hydra.run.dir of `propcover run`)")
    p.add_argument("--out", type=Path, help="the PNG (default: RUN_DIR/plan.png)")
    p.set_defaults(func=cmd_figure)
    p = sub.add_parser("table", help="mean ± std of every metric of metrics.json over the runs of one sweep")
    p.add_argument("sweep_dir")
    p.set_defaults(func=cmd_table)
