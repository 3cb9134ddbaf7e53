"""Benchmark of paper III-A: sampling, ball-pivoting connectivity and clustering.

Times each stage (sampler → connectivity → clusterer) on the three-blade default scene
``scene/bseries_rudder`` (or, if it cannot be imported, on the synthetic three-blade
propeller of ``propcover.plugins.sampler.synthetic``, said in the output) for the spacing
h = r_t = 0.05 m and h = 0.035 m (the paper's point count), and prints a Markdown table
with point, edge, cluster and component counts. Serial, one process; best of ``REPEAT``.
"""
from __future__ import annotations

import numpy as np

from propcover.core.testing import run_stage
from propcover.plugins.clusterer.affinity_propagation import AffinityPropagationClusterer
from propcover.plugins.clusterer.kmeans import KMeansClusterer
from propcover.plugins.connectivity.ball_pivoting import BallPivoting
from propcover.plugins.sampler.isoline import IsolineSampler
from propcover.plugins.sampler.uniform import UniformSampler
from timing import best_wall

REPEAT = 2


def scene():
    try:
        from propcover.plugins.scene.generated import BSeriesRudderScene

        return run_stage(BSeriesRudderScene, {}, {})["surfaces"], "scene/bseries_rudder (defaults, 3 blades)"
    except ImportError as exc:  # the scene family is another helper's; fall back honestly
        from propcover.plugins.sampler.synthetic import synthetic_propeller

        return synthetic_propeller(3), f"synthetic 3-blade propeller (bseries_rudder unavailable: {exc})"


def main() -> None:
    surfaces, label = scene()
    print(f"## Sampling, connectivity, clustering (paper III-A) on {label}\n")
    print("| sampler | h [m] | points (per surface) | t_sample [s] | E_c edges | isolated | t_bpa [s] "
          "| clusterer | clusters | components | t_cluster [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for h in (0.05, 0.035):
        for sampler in (IsolineSampler, UniformSampler):
            s, ts = best_wall(lambda: run_stage(sampler, {"spacing_m": h}, {"surfaces": surfaces})["samples"], REPEAT)
            a, ta = best_wall(lambda: run_stage(BallPivoting, {}, {"samples": s})["adjacency"], REPEAT)
            for clusterer, params in ((AffinityPropagationClusterer, {}), (KMeansClusterer, {})):
                c, tc = best_wall(lambda: run_stage(clusterer, params, {"samples": s, "adjacency": a})["clusters"], REPEAT)
                per = "/".join(str(int(k)) for k in np.bincount(s.surface_id, minlength=len(surfaces.names)))
                print(f"| {sampler.name} | {h} | {len(s)} ({per}) | {ts:.2f} | {len(a.edges)} | {len(a.isolated)} "
                      f"| {ta:.3f} | {clusterer.name} | {len(c.exemplars)} | {c.n_components} | {tc:.3f} |")
    print("\nPaper (Table I): 148 isoline points on one blade (Test 1a), 227 uniform (Test 1b), "
          "442 on three blades (Test 2).")


if __name__ == "__main__":
    main()
