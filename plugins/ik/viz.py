"""rerun logging of IK families: tool poses of every solution, robot ghosts at exemplars, removed points."""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.plugins.ik.artifacts import REASONS, IKFamilies

_PALETTE = np.array([[31, 119, 180], [255, 127, 14], [44, 160, 44], [148, 103, 189], [140, 86, 75],
                     [227, 119, 194], [127, 127, 127], [188, 189, 34], [23, 190, 207]], dtype=np.uint8)


def log_ik(ik: IKFamilies, rec: Any, path: str) -> None:
    """Tool axes of all solutions (coloured by cluster), exemplar ghosts, removed points in red."""
    import rerun as rr

    if len(ik.configs):
        col = _PALETTE[ik.cluster % len(_PALETTE)]
        rec.log(f"{path}/tool_axes", rr.Arrows3D(origins=ik.tool_p - 0.05 * ik.tool_n, vectors=0.05 * ik.tool_n,
                                                 colors=col))
    for c in np.unique(ik.ghost_cluster):
        G = ik.ghost_centers[ik.ghost_cluster == c]
        rec.log(f"{path}/ghosts/cluster_{int(c)}",
                rr.Points3D(G.reshape(-1, 3), radii=np.tile(ik.sphere_radius, len(G)),
                            colors=[(*_PALETTE[int(c) % len(_PALETTE)].tolist(), 60)]))
    if len(ik.removed):
        rec.log(f"{path}/removed", rr.Points3D(ik.points[ik.removed], radii=0.012, colors=[(230, 20, 20)],
                                                labels=[REASONS[int(r)] for r in ik.removed_reason]))
