"""Results of runs and sweeps: the paper's Table I, Test 1 ratios, Test 2 checks, Fig. 5/6.

This module is the one place that reads run folders for results:

* :func:`report` (``propcover report SWEEP_DIR... [--out DIR] [--markdown FILE]``): a
  Table I-like table with one column per sweep (mean ± std over its *verified* jobs) beside
  the paper's values, our extra rows, the Test 1 ratios (test1a / test1b), one Test 2 check
  line per job, and the figures ``fig5_isoline_vs_uniform.png`` / ``fig6_three_blades.png``.
  Writes ``table.md``, ``table.csv`` (aggregates), ``jobs.csv`` (one row per job) and the
  figures to ``--out``; ``--markdown`` also writes a results page (docs/results.md).
* :func:`table` (``propcover table SWEEP_DIR``): mean ± std of *every* numeric metric over
  the successful runs under one folder, for sweeps that are not the paper's tests.
* :func:`pareto` (``propcover pareto SWEEP_DIR... --out DIR``): sweeps over planner
  parameters (β, the turn cost, ...), one point per setting: sharp turns against tool path
  and trajectory time, the Pareto front marked (``pareto.md``, ``pareto_sharp_turns.png``).

The metric rows (labels, digits) are the verifier's (``plugins/verify/metrics.py``), which
also prints one run's metrics after ``propcover run``; the paper's numbers live here.

A sweep folder holds job folders (Hydra's ``<sweep dir>/<job number>``), each with
``run.json``, ``metrics.json`` and ``.hydra/overrides.yaml``. A job counts only when
run.json's status is ``ok`` and metrics.json's ``verified`` is true; the others are
counted and listed with the reason. A sweep's role (which paper column it stands beside)
is the ``experiment=`` override its jobs share, else the folder name. The rudder angle of a
job is its ``scene.rudder_angle_deg=`` override, else ``.hydra/config.yaml``'s value.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.plugins.verify.metrics import EXTRA, INT_KEYS, TABLE1, Row

# Table I of the paper: mean, std over 10 rudder angles (Intel i9 3.2 GHz); /work/shared/spec/scene.md
PAPER: dict[str, dict[str, tuple[float, float]]] = {
    "test1a": {"tool_path_length_m": (7.6, 1.1), "min_obstacle_distance_cm": (0.5, 0.1), "sharp_turns": (31, 3),
               "trajectory_time_s": (867, 11), "covered_points": (129, 7), "total_points": (148, 0),
               "computation_time_s": (602, 15)},
    "test1b": {"tool_path_length_m": (8.5, 2.5), "min_obstacle_distance_cm": (0.5, 0.1), "sharp_turns": (167, 4),
               "trajectory_time_s": (1710, 17), "covered_points": (196, 15), "total_points": (227, 0),
               "computation_time_s": (996, 16)},
    "test2": {"tool_path_length_m": (27.1, 2.7), "min_obstacle_distance_cm": (0.4, 0.1), "sharp_turns": (312, 7),
              "trajectory_time_s": (6601, 25), "covered_points": (364, 21), "total_points": (442, 0),
              "computation_time_s": (4311, 40)},
}
ROLE_TITLE = {"test1a": "one blade, isoline sampling, β = 10", "test1b": "one blade, uniform sampling, β = 0",
              "test2": "three blades, isoline sampling, β = 10"}


# (label, our metric, the paper's metric): the contact rows compare the surface part alone with the
# paper's totals, as our one-blade paths have lift-offs between C-space islands the paper's do not report
RATIOS = [("sharp turns", "sharp_turns", "sharp_turns"), ("trajectory time", "trajectory_time_s", "trajectory_time_s"),
          ("tool path length", "tool_path_length_m", "tool_path_length_m"),
          ("contact path length (paper: tool path length)", "tool_path_length_contact_m", "tool_path_length_m"),
          ("contact time (paper: trajectory time)", "contact_time_s", "trajectory_time_s")]
TIMES_OF_COMPUTING = ("computation_time_s", "wall_time_s")  # not counted for a job that was all cache hits
FIG5, FIG6 = "fig5_isoline_vs_uniform.png", "fig6_three_blades.png"
KEEP_MARKER = "<!-- text below this line is kept when `make results` regenerates this page -->"


# ------------------------------------------------------------------------------- reading
@dataclass
class Job:
    """One job folder of a sweep."""

    folder: Path
    name: str
    status: str
    error: str | None
    metrics: dict[str, Any]
    angle_deg: float | None
    experiment: str | None
    all_hits: bool = False  # every node a cache hit: the run re-read a result, it computed nothing

    @property
    def counted(self) -> bool:
        return self.status == "ok" and self.metrics.get("verified") is True

    @property
    def why_not(self) -> str:
        if self.status != "ok":
            return f"status {self.status}" + (f": {self.error.splitlines()[0][:160]}" if self.error else "")
        if not self.metrics:
            return "no metrics.json"
        return "not verified (metrics.json verified is not true)"

    def value(self, key: str) -> float | None:
        """Metric ``key`` as a float, or None; a job that was all cache hits has no computation
        or wall time to report (a resumed sweep re-reads its finished jobs in seconds)."""
        if self.all_hits and key in TIMES_OF_COMPUTING:
            return None
        v = self.metrics.get(key)
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


@dataclass
class Sweep:
    folder: Path
    jobs: list[Job]
    name: str = field(init=False)

    def __post_init__(self) -> None:
        self.name = self.folder.resolve().name

    @property
    def counted(self) -> list[Job]:
        return [j for j in self.jobs if j.counted]

    @property
    def role(self) -> str:
        """The paper test this sweep reproduces: the jobs' shared experiment, else the folder name."""
        exps = {j.experiment for j in self.jobs if j.experiment}
        return exps.pop() if len(exps) == 1 else self.name

    def values(self, key: str, scale: float = 1.0) -> list[float]:
        return [v * scale for v in finite_values(self.counted, key)]


def finite_values(jobs: list[Job], key: str) -> list[float]:
    """The finite values of metric ``key`` over ``jobs`` (jobs without it are left out)."""
    return [v for j in jobs if (v := j.value(key)) is not None and math.isfinite(v)]


def run_output(folder: Path | str, node: str, port: str) -> Any:
    """Output ``port`` of ``node`` of a finished run folder, read from the cache its run.json
    names; InputError (naming the run, node and cache) when the run or the entry is gone."""
    from propcover.core.cache import Cache
    from propcover.core.registry import REGISTRY

    REGISTRY.load()
    doc = _read_json(Path(folder) / "run.json")
    if doc is None or node not in doc.get("nodes", {}):
        raise InputError(f"{folder}: no run.json with a node {node!r} (is it a run folder?)")
    hit = Cache(doc["cache_root"]).get(doc["nodes"][node]["key"])
    if hit is None:
        raise InputError(f"{folder}: {node} is no longer in its cache {doc['cache_root']} (re-run it)")
    return hit[0][port]


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def _overrides(folder: Path) -> dict[str, str]:
    """``key=value`` overrides of a Hydra job (leading ``+``/``~`` stripped)."""
    import yaml

    try:
        items = yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text()) or []
    except (OSError, yaml.YAMLError):
        return {}
    out = {}
    for it in items if isinstance(items, list) else []:
        if isinstance(it, str) and "=" in it:
            k, v = it.split("=", 1)
            out[k.lstrip("+~")] = v.strip()
    return out


def _angle(folder: Path, ov: dict[str, str]) -> float | None:
    if "scene.rudder_angle_deg" in ov:
        try:
            return float(ov["scene.rudder_angle_deg"])
        except ValueError:
            return None
    import yaml

    try:
        cfg = yaml.safe_load((folder / ".hydra" / "config.yaml").read_text()) or {}
        return float(cfg["scene"]["rudder_angle_deg"])
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError):
        return None


def read_job(folder: Path, root: Path) -> Job:
    run = _read_json(folder / "run.json")
    metrics = _read_json(folder / "metrics.json") or {}
    ov = _overrides(folder)
    status = "unreadable run.json" if run is None else str(run.get("status", "unknown"))
    nodes = (run or {}).get("nodes") or {}
    all_hits = bool(nodes) and all(isinstance(n, dict) and n.get("hit") is True for n in nodes.values())
    return Job(folder=folder, name=str(folder.relative_to(root)) if folder != root else folder.name,
               status=status, error=None if run is None else run.get("error"), metrics=metrics,
               angle_deg=_angle(folder, ov), experiment=ov.get("experiment"), all_hits=all_hits)


def _job_order(p: Path) -> tuple:
    return tuple((0, int(s), "") if s.isdigit() else (1, 0, s) for s in p.parts)


def load_sweep(folder: Path | str, require_verified: bool = True) -> Sweep:
    """The jobs (folders with a run.json) under ``folder``; InputError if there is none, or
    (``require_verified``) if no job is verified."""
    root = Path(folder)
    if not root.is_dir():
        raise InputError(f"{root} is not a folder (give a sweep folder, e.g. runs/test1a)")
    jobs = [read_job(p.parent, root) for p in sorted(root.rglob("run.json"), key=lambda p: _job_order(p.parent))]
    if not jobs:
        raise InputError(f"{root}: no job folder (no run.json under it); is it a sweep folder?")
    sweep = Sweep(root, jobs)
    if require_verified and not sweep.counted:
        why = "; ".join(f"{j.name}: {j.why_not}" for j in jobs[:5]) + ("; …" if len(jobs) > 5 else "")
        raise InputError(f"{root}: no verified job among {len(jobs)} ({why})")
    return sweep


# ------------------------------------------------------------------------------- numbers
def mean_std(vals: list[float]) -> tuple[float, float] | None:
    """(mean, sample std) or None for no values; the std of one value is 0."""
    if not vals:
        return None
    m = sum(vals) / len(vals)
    s = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
    return m, s


def fmt(ms: tuple[float, float] | None, digits: int) -> str:
    return "–" if ms is None else f"{ms[0]:.{digits}f} ± {ms[1]:.{digits}f}"


def _angles(jobs: list[Job]) -> str:
    a = sorted({j.angle_deg for j in jobs if j.angle_deg is not None})
    return ", ".join(f"{x:g}" for x in a) or "–"


def _totals(jobs: list[Job]) -> str:
    t = sorted({int(v) for j in jobs if (v := j.value("total_points")) is not None})
    return "/".join(map(str, t)) or "–"


def _cell(sweep: Sweep, row: Row) -> str:
    s = fmt(mean_std(sweep.values(row.key, row.scale)), row.digits)
    return f"{s} / {_totals(sweep.counted)}" if row.key == "covered_points" else s


def _paper_cell(role: str, row: Row) -> str:
    p = PAPER.get(role, {})
    if row.key not in p:
        return ""
    s = fmt(p[row.key], 0 if row.key in ("sharp_turns", "trajectory_time_s", "covered_points",
                                         "computation_time_s") else 1)
    return f"{s} / {int(p['total_points'][0])}" if row.key == "covered_points" else s


def ratios(sweeps: list[Sweep]) -> list[dict[str, Any]] | None:
    """test1a / test1b of the :data:`RATIOS` metrics, ours and the paper's (None without both)."""
    by = {s.role: s for s in sweeps}
    if "test1a" not in by or "test1b" not in by:
        return None
    out = []
    for label, key, paper_key in RATIOS:
        a, b = mean_std(by["test1a"].values(key)), mean_std(by["test1b"].values(key))
        ours = a[0] / b[0] if a and b and b[0] != 0 else None
        paper = PAPER["test1a"][paper_key][0] / PAPER["test1b"][paper_key][0]
        out.append({"metric": label, "key": key, "ours": ours, "paper": paper,
                    "same_direction": None if ours is None else (ours < 1) == (paper < 1)})
    return out


def test2_checks(sweep: Sweep) -> list[tuple[bool, str]]:
    """Per job of a Test 2 sweep: (passed, line) for lift_offs == components − 1, verified,
    min obstacle distance > 0."""
    out = []
    for j in sorted(sweep.jobs, key=lambda j: (j.angle_deg is None, j.angle_deg or 0.0, j.name)):
        at = f"job {j.name} (rudder {j.angle_deg:g}°)" if j.angle_deg is not None else f"job {j.name}"
        if j.status != "ok" or not j.metrics:
            out.append((False, f"{at}: ✗ {j.why_not}"))
            continue
        lo, comp, d = j.value("lift_offs"), j.value("components"), j.value("min_obstacle_distance_cm")
        c1 = lo is not None and comp is not None and comp >= 1 and lo == comp - 1
        c2 = j.metrics.get("verified") is True
        c3 = d is not None and d > 0
        mark = lambda ok: "✓" if ok else "✗"  # noqa: E731
        lo_s = "–" if lo is None else f"{lo:g}"
        comp_s = "–" if comp is None else f"{comp - 1:g}"
        d_s = "–" if d is None else f"{d:.2f}"
        eq = "=" if c1 else "≠"
        sp = j.value("surface_pieces")
        sp_s = "" if sp is None or sp < 1 else f" (surface pieces − 1 = {sp - 1:g})"
        dp = j.value("dropped_points")
        if dp:
            sp_s += f", {dp:g} point{'s' * (dp != 1)} dropped"
        out.append((c1 and c2 and c3, f"{at}: lift-offs {lo_s} {eq} components − 1 = {comp_s}{sp_s} {mark(c1)} · "
                                      f"verified {mark(c2)} · min distance {d_s} cm > 0 {mark(c3)}"))
    return out


# ------------------------------------------------------------------------------- output
def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


def table_rows(sweeps: list[Sweep]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the Table I-like Markdown table."""
    header = ["metric"]
    for s in sweeps:
        header.append(f"{s.name} (ours)")
        if s.role in PAPER:
            header.append(f"{s.role} (paper)")
    rows = []
    for row in TABLE1 + EXTRA:
        r = [row.label]
        for s in sweeps:
            r.append(_cell(s, row))
            if s.role in PAPER:
                r.append(_paper_cell(s.role, row))
        rows.append(r)
    for label, f in (("jobs (verified / run)", lambda s: f"{len(s.counted)} / {len(s.jobs)}"),
                     ("rudder angles [°]", lambda s: _angles(s.counted))):
        r = [label]
        for s in sweeps:
            r.append(f(s))
            if s.role in PAPER:
                r.append("10 / 10" if label.startswith("jobs") else "10 in [−30, 30]")
        rows.append(r)
    return header, rows


def _csv(sweeps: list[Sweep]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    head = ["metric", "key"]
    for s in sweeps:
        head += [f"{s.name} mean", f"{s.name} std", f"{s.name} n", f"{s.name} paper mean", f"{s.name} paper std"]
    w.writerow(head)
    rows = TABLE1 + [Row("total points", "total_points", 0)] + EXTRA
    for row in rows:
        line: list[Any] = [row.label, row.key]
        for s in sweeps:
            vals = s.values(row.key, row.scale)
            ms = mean_std(vals)
            p = PAPER.get(s.role, {}).get(row.key)
            line += ["" if ms is None else f"{ms[0]:.6g}", "" if ms is None else f"{ms[1]:.6g}", len(vals),
                     "" if p is None else p[0], "" if p is None else p[1]]
        w.writerow(line)
    return buf.getvalue()


def _jobs_csv(sweeps: list[Sweep]) -> str:
    keys = sorted({k for s in sweeps for j in s.jobs for k, v in j.metrics.items()
                   if isinstance(v, (int, float, bool))})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["sweep", "job", "rudder_angle_deg", "status", "counted", "reason", *keys])
    for s in sweeps:
        for j in s.jobs:
            w.writerow([s.name, j.name, "" if j.angle_deg is None else j.angle_deg, j.status, int(j.counted),
                        "" if j.counted else j.why_not, *(j.metrics.get(k, "") for k in keys)])
    return buf.getvalue()


@dataclass
class Report:
    """What :func:`report` produced."""

    markdown: str
    files: list[Path]
    notes: list[str]  # one line per skipped figure or job


def report(folders: list[Path | str], out: Path | str | None = None, markdown: Path | str | None = None,
           angle_deg: float | None = None, figures: bool = True) -> Report:
    """Aggregate sweep folders into table.md / table.csv / jobs.csv / figures under ``out``
    (default: the first sweep's parent); see the module doc."""
    if not folders:
        raise InputError("give at least one sweep folder (e.g. runs/test1a)")
    sweeps = [load_sweep(f) for f in folders]
    names = [s.name for s in sweeps]
    if len(set(names)) != len(names):
        raise InputError(f"sweep folders must have different names (they name the columns): {names}")
    out_dir = Path(out) if out is not None else sweeps[0].folder.resolve().parent
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = ["## Table I", ""]
    lines += _md_table(*table_rows(sweeps))
    lines.append("")
    lines.append("Each column is mean ± std over the sweep's verified jobs (run.json status ok and "
                 "metrics.json verified); computation time is the sum of the stages' seconds in run.json "
                 "(cache hits count their lookup), wall time the run's.")
    rereads = [f"{s.name}/{j.name}" for s in sweeps for j in s.counted if j.all_hits]
    if rereads:
        lines += ["", f"Computation and wall time leave out {len(rereads)} job(s) whose every node was a cache "
                      f"hit (a resumed sweep re-read them; their times are lookups): {', '.join(rereads)}."]
    skipped = [(s, j) for s in sweeps for j in s.jobs if not j.counted]
    if skipped:
        lines += ["", "Jobs not counted:", ""] + [f"- {s.name}/{j.name}: {j.why_not}" for s, j in skipped]
    rat = ratios(sweeps)
    if rat is not None:
        lines += ["", "## Test 1: isoline (test1a) / uniform (test1b)", ""]
        lines += _md_table(["ratio test1a / test1b", "ours", "paper", "same direction"],
                           [[r["metric"], "–" if r["ours"] is None else f"{r['ours']:.2f}", f"{r['paper']:.2f}",
                             {True: "yes", False: "no", None: "–"}[r["same_direction"]]] for r in rat])
    for s in sweeps:
        if s.role == "test2":
            checks = test2_checks(s)
            lines += ["", f"## Test 2 checks ({s.name})", "",
                      f"{sum(ok for ok, _ in checks)} of {len(checks)} jobs pass all three checks.", ""]
            lines += [f"- {line}" for _, line in checks]
    files = []
    notes: list[str] = []
    if figures:
        for name, make in ((FIG5, fig5), (FIG6, fig6)):
            path, why = make(sweeps, out_dir / name, angle_deg)
            if path is None:
                notes.append(f"{name} skipped: {why}")
                lines += ["", f"({notes[-1]})"]
            else:
                files.append(path)
                lines += ["", f"![{why}]({name})"]
    md = "\n".join(lines) + "\n"
    for name, text in (("table.md", md), ("table.csv", _csv(sweeps)), ("jobs.csv", _jobs_csv(sweeps))):
        (out_dir / name).write_text(text)
        files.append(out_dir / name)
    if markdown is not None:
        files.append(write_page(Path(markdown), sweeps, md, out_dir, [Path(f) for f in folders], files))
    return Report(md, files, notes)


def write_page(page: Path, sweeps: list[Sweep], md: str, out_dir: Path, folders: list[Path],
               files: list[Path]) -> Path:
    """docs/results.md: how it was made, the report (figures linked relative to the page),
    and the hand-written text below :data:`KEEP_MARKER` of the page it replaces."""
    rel = os.path.relpath(out_dir.resolve(), page.resolve().parent)
    body = md
    for f in (FIG5, FIG6):
        body = body.replace(f"]({f})", f"]({Path(rel, f).as_posix()})")
    body = body.replace("\n## ", "\n### ").replace("## Table I", "### Table I", 1)
    kept = ""
    if page.exists():
        old = page.read_text()
        if KEEP_MARKER in old:
            kept = old.split(KEEP_MARKER, 1)[1].lstrip("\n")
    cmds = [f"propcover run -m +experiment={s.role} hydra.sweep.dir={Path(f).as_posix()}"
            for s, f in zip(sweeps, folders)]
    cmds.append("propcover report " + " ".join(Path(f).as_posix() for f in folders)
                + f" --out {out_dir.as_posix()} --markdown {page.as_posix()}")
    roles = [f"- {s.name}: {ROLE_TITLE.get(s.role, s.role)}" for s in sweeps]
    text = "\n".join([
        "# Results on our scene", "",
        "Generated by `make results` (experiments/report.py) from verified runs only: the verifier resamples",
        "each trajectory and checks limits, the exact (coal) distances of the exported URDF bodies to",
        "every obstacle and surface mesh, no-go regions, the clearance (2e) and contact within",
        "τ_p / τ_o of the blade; a job that fails is not counted.", "",
        "Sweeps:", *roles, "", "made with:", "", "```sh", *cmds, "```", "",
        body.rstrip("\n"), "", KEEP_MARKER, "", kept.rstrip("\n"), ""])
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text.rstrip("\n") + "\n")
    return page


# ------------------------------------------------------------------------------- others
def summarise(rows: list[dict[str, float]]) -> dict[str, tuple[float, float, int]]:
    """metric -> (mean, sample std, count) over the rows that have it."""
    out = {}
    for k in sorted({k for r in rows for k in r}):
        vals = [r[k] for r in rows if k in r and math.isfinite(r[k])]
        if vals:
            m, s = mean_std(vals)  # type: ignore[misc]
            out[k] = (m, s, len(vals))
    return out


def table(root: Path, write: bool = True) -> str:
    """Markdown table of mean ± std of every numeric metric over the successful runs under
    ``root`` (any sweep; :func:`report` is the Table I view). Writes table.md / table.csv there."""
    sweep = load_sweep(root, require_verified=False)
    ok = [j for j in sweep.jobs if j.status == "ok" and j.metrics]
    if not ok:
        raise InputError(f"no successful run with a metrics.json under {root}")
    nums = [{k: float(v) for k, v in j.metrics.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
            for j in ok]
    summary = summarise(nums)
    lines = [f"runs: {len(ok)} under {root}", "", "| metric | mean ± std | n |", "|---|---|---|"]
    lines += [f"| {k} | {m:.4g} ± {s:.2g} | {n} |" for k, (m, s, n) in summary.items()]
    md = "\n".join(lines) + "\n"
    if write:
        (root / "table.md").write_text(md)
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["run", *summary])
        for j, r in zip(ok, nums):
            w.writerow([j.name, *(r.get(k, "") for k in summary)])
        (root / "table.csv").write_text(buf.getvalue())
    return md


# ------------------------------------------------------------------------------- figures
def read_tool_path(job: Job) -> tuple[np.ndarray, np.ndarray] | None:
    """(positions (K, 3) [m], contact (K,) bool) from a job's tool_path.csv, None if absent or bad."""
    f = job.folder / "tool_path.csv"
    if not f.is_file():
        return None
    try:
        a = np.loadtxt(f, delimiter=",", skiprows=1, ndmin=2)
    except ValueError:
        return None
    if a.shape[1] < 5 or len(a) < 2:
        return None
    return a[:, 1:4], a[:, 4] > 0.5


def _meshes(job: Job) -> tuple[list[Any], list[Any]]:
    """(blade meshes, rudder meshes) from the job's scene/*.stl: blades are ``blade_*.stl``
    (the surfaces of the bseries scene; else every STL but rudder/hub/prop_*), the rudder
    ``rudder*.stl``."""
    import trimesh

    scene = job.folder / "scene"
    blades = sorted(scene.glob("blade_*.stl")) or sorted(
        p for p in scene.glob("*.stl") if not p.name.startswith(("rudder", "hub", "prop_")))
    load = lambda p: trimesh.load(p, force="mesh")  # noqa: E731
    return [load(p) for p in blades], [load(p) for p in sorted(scene.glob("rudder*.stl"))]


def _outline(mesh: Any, angle_deg: float = 25.0) -> np.ndarray:
    """(E, 2, 3) feature edges of a mesh: boundary edges and edges between faces bent more
    than ``angle_deg`` (a foil's trailing edge and cap rims: its outline)."""
    import trimesh

    sharp = mesh.face_adjacency_edges[mesh.face_adjacency_angles > np.radians(angle_deg)]
    boundary = mesh.edges_sorted[trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)]
    return np.asarray(mesh.vertices)[np.vstack([sharp.reshape(-1, 2), boundary.reshape(-1, 2)])]


def _candidates(sweep: Sweep) -> dict[float, Job]:
    """Verified jobs with a tool_path.csv and a rudder angle, by angle."""
    return {j.angle_deg: j for j in sweep.counted if j.angle_deg is not None and (j.folder / "tool_path.csv").is_file()}


def _choose(angles: set[float], want: float | None) -> float | None:
    if not angles:
        return None
    if want is None:
        return min(angles, key=lambda a: (abs(a), a))
    near = [a for a in angles if abs(a - want) < 1e-6]
    return near[0] if near else None


def _draw(ax: Any, job: Job, colour_by_time: bool, rudder: bool, title: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    tp = read_tool_path(job)
    assert tp is not None
    p, c = tp
    blades, rudders = _meshes(job)
    pts = []  # the view is framed on the blades (and rudder); far lift-off excursions are clipped
    for m in blades:
        V = np.asarray(m.vertices)
        ax.add_collection3d(Poly3DCollection(V[np.asarray(m.faces)], facecolor=(0.83, 0.83, 0.83), edgecolor="none",
                                             alpha=0.55))
        pts.append(V)
    if rudder:
        for m in rudders:
            ax.add_collection3d(Line3DCollection(_outline(m), colors="0.35", linewidths=0.6, axlim_clip=True))
            pts.append(np.asarray(m.vertices))
    seg = np.stack([p[:-1], p[1:]], axis=1)
    on = c[:-1] & c[1:]
    if colour_by_time:
        lc = Line3DCollection(seg[on], cmap="viridis", linewidths=1.2, axlim_clip=True)
        lc.set_array(np.flatnonzero(on).astype(float))
    else:
        lc = Line3DCollection(seg[on], colors="tab:green", linewidths=1.2, axlim_clip=True)
    ax.add_collection3d(lc)
    ax.add_collection3d(Line3DCollection(seg[~on], colors="red", linewidths=0.9, axlim_clip=True))
    allp = np.vstack(pts or [p])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.15 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad); ax.set_ylim(lo[1] - pad, hi[1] + pad); ax.set_zlim(lo[2] - pad, hi[2] + pad)
    ax.set_box_aspect(np.maximum(hi - lo + 2 * pad, 1e-3))
    ax.set_xlabel("x [m] (aft)"); ax.set_ylabel("y [m]"); ax.set_zlabel("z [m]")
    ax.set_title(title, fontsize=9)


def _legend(fig: Any, contact_label: str, contact_colour: str, rudder: bool) -> None:
    from matplotlib.lines import Line2D

    h = [Line2D([], [], color=contact_colour, lw=1.5, label=contact_label),
         Line2D([], [], color="red", lw=1.5, label="tool lift-off")]
    if rudder:
        h.append(Line2D([], [], color="0.35", lw=1.0, label="rudder outline"))
    fig.legend(handles=h, loc="lower center", ncol=len(h), fontsize=8, frameon=False)


def _metric_text(j: Job, key: str, fmt: str) -> str:
    """A metric of the job formatted for a figure title, or – when it has none."""
    return "–" if j.value(key) is None else format(j.value(key), fmt)


def _job_title(s: Sweep, j: Job) -> str:
    v = lambda k, f: _metric_text(j, k, f)  # noqa: E731
    return (f"{s.name} ({ROLE_TITLE.get(s.role, s.role)}), rudder {j.angle_deg:g}°\n"
            f"{v('sharp_turns', '.0f')} sharp turns, tool path {v('tool_path_length_m', '.1f')} m, "
            f"{v('lift_offs', '.0f')} lift-offs, {v('trajectory_time_s', '.0f')} s")


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig5(sweeps: list[Sweep], path: Path, angle_deg: float | None = None) -> tuple[Path | None, str]:
    """Tool path with isoline costs (test1a) and without (test1b) at one rudder angle, side
    by side (the paper's Fig. 5). Returns (file, caption) or (None, why it was skipped)."""
    by = {s.role: s for s in sweeps}
    for role in ("test1a", "test1b"):
        if role not in by:
            return None, f"no {role} sweep given"
    ca, cb = _candidates(by["test1a"]), _candidates(by["test1b"])
    a = _choose(set(ca) & set(cb), angle_deg)
    if a is None:
        return None, ("no rudder angle with a verified job and tool_path.csv in both test1a and test1b"
                      + (f" at {angle_deg:g}°" if angle_deg is not None else ""))
    plt = _plt()
    fig = plt.figure(figsize=(13, 6.5))
    for k, (s, j) in enumerate(((by["test1a"], ca[a]), (by["test1b"], cb[a]))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        _draw(ax, j, colour_by_time=True, rudder=False, title=_job_title(s, j))
        ax.view_init(elev=10, azim=-12)  # from aft: the blade's pressure face
    _legend(fig, "tool on the blade (colour: path order, dark → light)", "#21918c", rudder=False)
    fig.suptitle("Tool path with isoline costs (left) and without (right)")
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path), f"Fig. 5: test1a vs test1b at rudder {a:g}°"


def fig6(sweeps: list[Sweep], path: Path, angle_deg: float | None = None) -> tuple[Path | None, str]:
    """A Test 2 job: the three blades, the contact tool path (green), the lift-offs (red) and
    the rudder outline (the paper's Fig. 6). Returns (file, caption) or (None, why)."""
    by = {s.role: s for s in sweeps}
    if "test2" not in by:
        return None, "no test2 sweep given"
    cand = _candidates(by["test2"])
    a = _choose(set(cand), angle_deg)
    if a is None:
        at = f" at {angle_deg:g}°" if angle_deg is not None else ""
        return None, f"no verified test2 job with tool_path.csv{at}"
    plan_figure(cand[a], path, _job_title(by["test2"], cand[a]))
    return Path(path), f"Fig. 6: test2 at rudder {a:g}°"


def plan_figure(job: Job, path: Path | str, title: str) -> Path:
    """One run's plan in the paper's Fig. 6 style: the blades, the contact tool path (green),
    the lift-offs (red) and the rudder outline."""
    plt = _plt()
    fig = plt.figure(figsize=(9, 8))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    _draw(ax, job, colour_by_time=False, rudder=True, title=title)
    ax.view_init(elev=15, azim=-35)
    _legend(fig, "tool on the blade", "tab:green", rudder=True)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def run_figure(folder: Path | str, path: Path | str) -> Path:
    """:func:`plan_figure` of one run folder (any scene: ship-size propellers too); InputError
    when the run did not finish or wrote no tool path."""
    root = Path(folder)
    if not (root / "run.json").is_file():
        raise InputError(f"{root}: no run.json (give the folder of a finished `propcover run`)")
    job = read_job(root, root.parent)
    if job.status != "ok" or not (root / "tool_path.csv").is_file():
        raise InputError(f"{root}: the run has status {job.status!r} and "
                         f"{'a' if (root / 'tool_path.csv').is_file() else 'no'} tool_path.csv: nothing to draw")
    v = lambda k, f: _metric_text(job, k, f)  # noqa: E731
    angle = "" if job.angle_deg is None else f", rudder {job.angle_deg:g}°"
    title = (f"{root.name}: {v('covered_points', '.0f')} of {v('total_points', '.0f')} points{angle}\n"
             f"tool path {v('tool_path_length_m', '.1f')} m, {v('lift_offs', '.0f')} lift-offs, "
             f"{v('trajectory_time_s', '.0f')} s, verified: {job.metrics.get('verified')}")
    return plan_figure(job, path, title)


# ------------------------------------------------------------------------------- parameter sweeps
PARETO_Y = "sharp_turns"
PARETO_X = ("tool_path_length_m", "trajectory_time_s")
PARETO_FIG = "pareto_{y}.png"
SETTING_IGNORED = ("scene.rudder_angle_deg",)  # and hydra.*, cache.*, executor.*: they do not change a plan
SETTING_IGNORED_PREFIXES = ("hydra.", "cache.", "executor.")


@dataclass
class Setting:
    """The verified jobs of one parameter setting (their overrides except the rudder angle)."""

    label: str
    jobs: list[Job]

    def stats(self, key: str) -> tuple[float, float] | None:
        """(mean, std) of ``key`` over the jobs that have a finite value, or None."""
        return mean_std(finite_values(self.jobs, key))

    def mean(self, key: str) -> float | None:
        ms = self.stats(key)
        return None if ms is None else ms[0]

    def std(self, key: str) -> float | None:
        ms = self.stats(key)
        return None if ms is None else ms[1]


def settings_of(folders: list[Path | str]) -> tuple[list[Setting], list[str]]:
    """Verified jobs under ``folders`` grouped by setting, in first-seen order, and notes on
    the jobs left out and on settings run at different rudder angles (not comparable means)."""
    groups: dict[str, list[Job]] = {}
    notes = []
    for f in folders:
        sweep = load_sweep(f, require_verified=False)
        for j in sweep.jobs:
            if not j.counted:
                notes.append(f"{j.folder}: not counted ({j.why_not})")
                continue
            ov = _overrides(j.folder)
            label = " ".join(f"{k}={v}" for k, v in sorted(ov.items()) if k not in SETTING_IGNORED
                             and not k.startswith(SETTING_IGNORED_PREFIXES)) or "defaults"
            groups.setdefault(label, []).append(j)
    if not groups:
        raise InputError(f"no verified job under {', '.join(map(str, folders))}")
    out = [Setting(k, v) for k, v in groups.items()]
    angles = {s.label: sorted({j.angle_deg for j in s.jobs if j.angle_deg is not None}) for s in out}
    if len({tuple(a) for a in angles.values()}) > 1:
        notes.append("the settings were run at different rudder angles, so their means are not comparable: "
                     + "; ".join(f"{k}: {', '.join(f'{a:g}' for a in v)}" for k, v in angles.items()))
    return out, notes


def pareto_front(points: list[tuple[float, ...]]) -> list[bool]:
    """Which points (all coordinates to minimise) no other point dominates (≤ in all, < in one)."""
    return [not any(all(q <= p for q, p in zip(o, pt)) and any(q < p for q, p in zip(o, pt))
                    for o in points if o is not pt) for pt in points]


def pareto(folders: list[Path | str], out: Path | str, y: str = PARETO_Y,
           xs: tuple[str, ...] = PARETO_X) -> Report:
    """Sweeps over planner parameters (e.g. ``ll_graph.beta``): per setting the mean of ``y``
    (default sharp turns) and of each cost in ``xs`` (tool path, trajectory time) over its
    verified jobs, which settings no other beats in ``y`` and all of ``xs`` (the Pareto front),
    a table ``pareto.md`` and a plot of ``y`` against each of ``xs`` with the front drawn."""
    settings, notes = settings_of(folders)
    keys = (y, *xs)
    rows = [s for s in settings if all(s.mean(k) is not None for k in keys)]
    if not rows:
        raise InputError(f"no setting has all of {', '.join(keys)} in its metrics.json")
    pts = [tuple(float(s.mean(k)) for k in keys) for s in rows]  # type: ignore[arg-type]
    front = pareto_front(pts)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    header = ["setting", "jobs", *keys, "on the front"]
    body = [[f"`{s.label}`", str(len(s.jobs)), *(f"{s.mean(k):.4g} ± {s.std(k):.2g}" for k in keys),
             "yes" if f else "no"] for s, f in zip(rows, front)]
    md = "\n".join([f"## Pareto front: {y} against {', '.join(xs)}", "",
                    *_md_table(header, body), "",
                    "Mean ± std over each setting's verified jobs (the rudder angles it ran); a setting is on "
                    f"the front when no other has a lower or equal mean in {y} and in every one of "
                    f"{', '.join(xs)}, lower in one.", *([""] + [f"- {n}" for n in notes] if notes else [])]) + "\n"
    files = [out_dir / "pareto.md"]
    files[0].write_text(md)
    plt = _plt()
    fig, axes = plt.subplots(1, len(xs), figsize=(6.5 * len(xs), 5), squeeze=False)
    for ax, x in zip(axes[0], xs):
        xy = [(s.mean(x), s.mean(y), s.std(x), s.std(y)) for s in rows]
        for (mx, my, sx, sy), f, s in zip(xy, front, rows):
            ax.errorbar(mx, my, xerr=sx, yerr=sy, fmt="o", color="#c0392b" if f else "#7f8c8d", capsize=3)
            ax.annotate(s.label.replace(" ", "\n"), (mx, my), textcoords="offset points", xytext=(6, 4), fontsize=7)
        ax.plot([], [], "o", color="#c0392b", label="on the Pareto front (all costs)")
        ax.plot([], [], "o", color="#7f8c8d", label="dominated")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{y} against the path costs, one point per setting (mean ± std over its jobs)")
    fig.tight_layout()
    files.append(out_dir / PARETO_FIG.format(y=y))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    return Report(md, files, notes)
