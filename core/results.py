"""Aggregate ``metrics.json`` of many runs (a sweep) into a mean ± std table.

Each run folder's ``metrics.json`` is a flat JSON object of numbers (and strings, which
are ignored). ``propcover table SWEEP_DIR`` prints the table as Markdown and writes
``table.md`` and ``table.csv`` next to the runs.
"""
from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

from propcover.core.errors import InputError


def collect(root: Path) -> list[tuple[Path, dict[str, float]]]:
    """(run folder, numeric metrics) for every successful run under ``root``."""
    rows = []
    for m in sorted(root.rglob("metrics.json")):
        run = m.parent
        status = "ok"
        if (run / "run.json").exists():
            status = json.loads((run / "run.json").read_text()).get("status", "ok")
        if status != "ok":
            continue
        doc = json.loads(m.read_text())
        rows.append((run, {k: float(v) for k, v in doc.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}))
    return rows


def summarise(rows: list[dict[str, float]]) -> dict[str, tuple[float, float, int]]:
    """metric -> (mean, sample std, count)."""
    keys = sorted({k for r in rows for k in r})
    out = {}
    for k in keys:
        vals = [r[k] for r in rows if k in r and math.isfinite(r[k])]
        if not vals:
            continue
        mean = sum(vals) / len(vals)
        std = math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
        out[k] = (mean, std, len(vals))
    return out


def table(root: Path, write: bool = True) -> str:
    """Markdown table of mean ± std over the runs under ``root``."""
    rows = collect(root)
    if not rows:
        raise InputError(f"no successful run with a metrics.json under {root}")
    summary = summarise([r for _, r in rows])
    lines = [f"runs: {len(rows)} under {root}", "", "| metric | mean ± std | n |", "|---|---|---|"]
    for k, (mean, std, n) in summary.items():
        lines.append(f"| {k} | {mean:.4g} ± {std:.2g} | {n} |")
    md = "\n".join(lines) + "\n"
    if write:
        (root / "table.md").write_text(md)
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["run", *summary])
        for run, r in rows:
            w.writerow([str(run.relative_to(root)), *(r.get(k, "") for k in summary)])
        (root / "table.csv").write_text(buf.getvalue())
    return md
