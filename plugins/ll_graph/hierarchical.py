"""ll_graph/hierarchical: the LL-GTSP of eq. (7) on Ξ_LL, guided by the HL tour."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from propcover.core.errors import ConfigError
from propcover.core.params import component, param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.plugins.connectivity.artifacts import Adjacency
from propcover.motion.classes import counts_text
from propcover.motion.lazy import planner_summary
from propcover.motion.families import family_table
from propcover.plugins.connector.settings import ConnectionParams
from propcover.plugins.gtsp.artifacts import GTSPInstance, GTSPTour
from propcover.plugins.hl_graph.artifacts import HLGraph
from propcover.plugins.ik.artifacts import IKFamilies
from propcover.plugins.ll_graph.artifacts import LLGraph
from propcover.plugins.ll_graph.build import build_ll
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.robot.artifacts import RobotSpec


@dataclass
class LLParams(ConnectionParams):
    liftoffs: str = param("all", choices=("lazy", "all"),
                          help="lift-off candidates planned: all = every candidate first (the paper; default, "
                               "since one LL-GTSP solve costs 82 s on Test 2 and the lazy rounds need many); "
                               "lazy = only those the tour uses (#22)")
    beta: float = param(10.0, ge=0.0, help="β of the isoline term Δφ = β|φ_i − φ_j| (paper: 10 isoline, 0 uniform)")
    exemplar_edges: bool = param(True, help="also join the guide's exemplar nodes by their HL A/B connections "
                                            "(E/F edges between non-neighbours; ours, false = the paper)")
    island_rounds: int = param(8, ge=0, help="rounds that propagate the main piece's configurations into points "
                                             "the guide's families leave as islands, with IK collision repair "
                                             "(ours; 0 = the paper: the guide's family only)")
    island_tilt: float = param(0.1, ge=0.0, help="in the island walks, the collision repair may tilt the tool "
                                                 "axis within |σ_t·n + 1| ≤ this (< τ_o; 0 = axis exactly −n)")
    island_seed_hops: int = param(2, ge=1, help="an island point that no walk from its neighbours reaches is tried "
                                                "from main-piece nodes up to this many point edges away (1 = "
                                                "neighbours only)")
    island_outward: bool = param(True, help="an island point that no walk from the main piece reaches is walked "
                                            "out of, from its nodes into its main-piece neighbours (ours; "
                                            "false = inward walks only)")
    min_piece_points: int = param(3, ge=1, help="surface pieces (E/F-connected) of fewer points of their own (points "
                                                "no main piece holds) are not covered: "
                                                "each would cost a touch-down, two lift-offs, for a spot of one "
                                                "tool disk (two points h apart fit under it; ours; 1 = cover every "
                                                "point, the paper)")
    cover_nodes_only: bool = param(True, help="offer the tour only the nodes of the fewest surface pieces that "
                                              "hold every point: a node elsewhere can only add a lift-off "
                                              "(ours; false = every node, the paper)")
    piece_liftoff_pairs: int = param(4, ge=0, help="lift-off candidates planned between every two surface pieces "
                                                   "left after the island continuation (nearest pairs in "
                                                   "‖ξ_i − ξ_j‖_A; ours; 0 = the paper: guide lift-offs only)")
    liftoff_retries: int = param(1, ge=0, help="planner attempts with other seeds for a lift-off candidate whose "
                                               "first call spent its budget of states checked; 0 = one call each")
    max_liftoff_pairs: int = param(16, ge=0, help="planner calls per guide lift-off: the point pairs with the "
                                                  "smallest ‖ξ_i − ξ_j‖_A; 0 = all pairs (paper)")
    turn_cost: str = param("none", choices=("none", "headings"),
                           help="none = eq. (7) (the paper); headings = a direction-expanded LL-GTSP: every node "
                                "split into turn_headings copies, surface edges pay turn_weight for turning away "
                                "from a copy's heading (ours, #27; plugins/ll_graph/turns.py)")
    turn_headings: int = param(4, ge=2, help="headings per node with turn_cost = headings: ±isoline tangent, ±φ "
                                             "gradient at 4; evenly spaced between them above")
    turn_weight: float = param(3.0, ge=0.0, help="γ: cost of a reversal at each end of a surface edge with "
                                                 "turn_cost = headings [cost units, as ‖Δξ‖_A]; ∝ the angle past "
                                                 "turn_free_deg")
    turn_free_deg: float = param(10.0, ge=0.0, lt=180.0, help="deviation from a heading that costs nothing "
                                                              "(turn_cost = headings) [deg]")
    solver: Any = component("gtsp", "lkh_noon_bean", group="tour_gtsp",
                            help="GTSP solver of the lazy rounds, the one the tour node uses (config: ${tour_gtsp})")
    f_tier: bool = param(True, help="F edges in their own tier above every E path (eq. 7, the paper); false = "
                                    "priced with E (both are contact moves), so a tour takes one F edge along "
                                    "its row rather than a detour of E edges (ours, #27)")

    def validate(self, where: str) -> None:
        if self.island_tilt >= self.tau_o:
            raise ConfigError(f"{where}.island_tilt = {self.island_tilt} must be below tau_o = {self.tau_o}: "
                              "a walk step tilted that far would fail the orientation check (4b)")


@register
class HierarchicalLL(Stage):
    """LL-GTSP: one GTSP set per point (the guide's family, more around islands); cases E–H; F and G paths stored."""

    family = "ll_graph"
    name = "hierarchical"
    version = "9"
    Params = LLParams
    inputs = {"hl_tour": GTSPTour, "hl": HLGraph, "ik": IKFamilies, "samples": Samples, "adjacency": Adjacency,
              "robot": RobotSpec, "collision": CollisionModel, "surfaces": SurfaceSet}
    outputs = {"instance": GTSPInstance, "ll": LLGraph}
    description = "LL-GTSP of eq. (7) (f_lin, f_S, isoline term, RRT-Connect lift-offs of the guide)"

    def run(self, inputs, ctx):
        p = self.params
        table = family_table(inputs["ik"], inputs["samples"], inputs["adjacency"])
        inst, ll = build_ll(table, inputs["hl"], inputs["hl_tour"], inputs["robot"], inputs["collision"], p, ctx,
                            surfaces=inputs["surfaces"], inputs=inputs)
        st = ll.stats
        dropped = st["dropped_points"]
        ctx.note(f"LL-GTSP: {st['n_points']} points / {st['n_nodes']} nodes, {st['surface_pieces']} surface "
                 f"pieces ({st['surface_pieces_guide_families']} with the guide's families only), "
                 + (f"{len(dropped)} point(s) dropped (pieces < min_piece_points: points "
                    f"{', '.join(map(str, dropped))}), " if dropped else "")
                 + f"{st['pruned_nodes']} node(s) outside the fewest cover removed, "
                 f"{st['components']} components, guide lift-offs {st['guide_liftoffs']}; directed edges per class "
                 f"{counts_text(st['edges'])}; " + planner_summary(st))
        return {"instance": inst, "ll": ll}

    def log(self, outputs, rec, path):
        from propcover.motion.viz import log_ll

        log_ll(outputs["ll"], rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        from propcover.motion.viz import write_instance

        return write_instance(outputs["instance"], folder, "ll")
