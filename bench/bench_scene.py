"""Scene generation: seconds to build the generated scenes and the size of their meshes.

Prints a Markdown table: per config (default and small), the best-of-3 wall time of
``scene/bseries_rudder`` and the vertex/triangle counts of the surfaces and obstacles,
plus the median edge length of the blade surfaces (the geodesic resolution).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import yaml

from propcover.core.params import build_params
from propcover.plugins.scene.generated import BSeriesRudderParams, generate

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "scene"


def load(name: str) -> BSeriesRudderParams:
    doc = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    doc.pop("plugin")
    return build_params(BSeriesRudderParams, doc, f"scene/{name}")


def main() -> None:
    rows = []
    for name in ("bseries_rudder", "bseries_small"):
        p = load(name)
        best = np.inf
        for _ in range(3):
            t = time.perf_counter()
            surfaces, obstacles, _, _ = generate(p)
            best = min(best, time.perf_counter() - t)
        edges = np.concatenate([np.linalg.norm(V[F[:, [1, 2, 0]]] - V[F], axis=-1).ravel()
                                for V, F in zip(surfaces.vertices, surfaces.faces)])
        rows.append((name, best, len(surfaces.names), sum(len(v) for v in surfaces.vertices),
                     sum(len(f) for f in surfaces.faces), len(obstacles.names),
                     sum(len(v) for v in obstacles.vertices), sum(len(f) for f in obstacles.faces),
                     1000 * float(np.median(edges))))
    print("| config | seconds | surfaces | surface vertices | surface triangles | obstacles "
          "| obstacle vertices | obstacle triangles | median blade edge [mm] |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r[0]} | {r[1]:.3f} | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]} | {r[7]} | {r[8]:.1f} |")


if __name__ == "__main__":
    main()
