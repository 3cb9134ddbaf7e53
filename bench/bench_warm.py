"""A warm run (every node a cache hit): where its seconds go.

    .venv/bin/python bench/bench_warm.py [RUN_FOLDER] [--repeat 3]

With a run folder, re-runs that run's command line (``.hydra/overrides.yaml``) against its
cache (``run.json``'s ``cache_root``) ``--repeat`` times into temporary folders; without one,
runs the small scene (``scene=bseries_small``) once cold on a fresh cache first. Prints, per
repeat, the process's wall time and its split:

* startup: the interpreter, Hydra's composition (twice: the config guard's check, then
  Hydra's own), the plugin registry (process wall − run.json ``seconds``);
* nodes: Σ of the nodes' seconds (cache lookups: read, verify, decode);
* log + export: the rerun recording and the run folder's files (run.json ``seconds`` − nodes).

Exits 1 if a repeat computed a node (the cache was written by other code or params: the
table would not be a warm run's). Issue #22's figure is Test 2's warm run (target ≤ 3 s).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from timing import propcover_run

import yaml


def propcover(args: list[str], cache: Path, out: Path) -> tuple[dict, float]:
    """Run ``propcover run ARGS`` into ``out`` with ``cache`` → (run.json, process wall seconds)."""
    return propcover_run([*args, f"cache.root={cache}"], cache, out)


def overrides_of(run: Path) -> list[str]:
    """The command-line overrides a run folder was made with, minus where it went."""
    f = run / ".hydra" / "overrides.yaml"
    if not f.is_file():
        raise SystemExit(f"bench_warm: {f} not found: is {run} a propcover run folder?")
    return [o for o in yaml.safe_load(f.read_text()) or []
            if not o.split("=", 1)[0].lstrip("+~").startswith(("hydra.run.dir", "cache.root"))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", nargs="?", type=Path, help="a finished run folder (default: the small scene, cold first)")
    ap.add_argument("--repeat", type=int, default=3, help="warm runs [default 3]")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="propcover-bench-warm-") as tmp:
        if a.run is None:
            args, cache = ["scene=bseries_small"], Path(tmp) / "cache"
            _, wall = propcover(args, cache, Path(tmp) / "cold")
            print(f"small scene cold: {wall:.1f} s (fills the cache)\n")
        else:
            doc = json.loads((a.run / "run.json").read_text())
            args, cache = overrides_of(a.run), Path(doc["cache_root"])
        rows, ok = [], True
        for k in range(a.repeat):
            doc, wall = propcover(args, cache, Path(tmp) / f"warm{k}")
            nodes = doc["nodes"]
            computed = [n for n, r in nodes.items() if not r["hit"]]
            ok &= not computed
            node_s = sum(r["seconds"] for r in nodes.values())
            rows.append([str(k + 1), f"{wall:.2f}", f"{wall - doc['seconds']:.2f}", f"{node_s:.2f}",
                         f"{doc['seconds'] - node_s:.2f}", f"{len(computed)} / {len(nodes)}"])
    print(f"propcover run {' '.join(args)}  (cache {cache})\n")
    head = ["repeat", "wall [s]", "startup [s]", "nodes [s]", "log + export [s]", "nodes computed"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    if not ok:
        print("\nnot a warm run: some node was computed (the cache holds other code's or params' entries)",
              file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
