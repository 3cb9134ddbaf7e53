"""hl_graph/hierarchical: the HL-GTSP of eq. (6) on the IK families at the exemplars."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.motion.classes import counts_text
from propcover.motion.lazy import planner_summary
from propcover.motion.families import family_table
from propcover.plugins.connector.settings import ConnectionParams
from propcover.plugins.gtsp.artifacts import GTSPInstance
from propcover.plugins.hl_graph.artifacts import HLGraph
from propcover.plugins.hl_graph.build import build_hl
from propcover.plugins.ik.artifacts import IKFamilies
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.robot.artifacts import RobotSpec


@dataclass
class HLParams(ConnectionParams):
    tau_c_m: float = param(1.0, ge=0.0, link="paper.tau_c_m",
                           help="τ_C: max exemplar distance of a cross-component lift-off [m]")
    max_cross_pairs: int = param(12, ge=0, help="planner calls per pair of components: the cluster pairs "
                                                "within τ_C with the smallest ‖ξ̄_i − ξ̄_j‖_A; 0 = all (paper)")


@register
class HierarchicalHL(Stage):
    """HL-GTSP: groups = IK families at exemplars; cases A–D; one RRT path per lift-off cluster pair."""

    family = "hl_graph"
    name = "hierarchical"
    version = "3"
    Params = HLParams
    inputs = {"ik": IKFamilies, "samples": Samples, "adjacency": Adjacency, "robot": RobotSpec,
              "collision": CollisionModel, "surfaces": SurfaceSet}
    outputs = {"instance": GTSPInstance, "hl": HLGraph}
    description = "HL-GTSP of eq. (6) (f_lin, f_S, RRT-Connect lift-offs between representatives)"

    def run(self, inputs, ctx):
        p = self.params
        table = family_table(inputs["ik"], inputs["samples"], inputs["adjacency"])
        inst, hl = build_hl(table, inputs["robot"], inputs["collision"], p, p.tau_c_m, p.max_cross_pairs, ctx,
                            surfaces=inputs["surfaces"])
        st = hl.stats
        ctx.note(f"HL-GTSP: {st['n_clusters']} clusters, {st['n_nodes']} nodes; directed edges per class "
                 f"{counts_text(st['edges'])}; " + planner_summary(st))
        return {"instance": inst, "hl": hl}

    def log(self, outputs, rec, path):
        from propcover.motion.viz import log_hl

        log_hl(outputs["hl"], rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        from propcover.motion.viz import write_instance

        return write_instance(outputs["instance"], folder, "hl")
