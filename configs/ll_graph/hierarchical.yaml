# ll_graph/hierarchical: LL-GTSP: one GTSP set per point (the guide's family, more around islands); cases E–H; F and G paths stored.
# Params of the stages that connect configurations: the connector, ε, the planner, seeds.
# generated from propcover.plugins.ll_graph.hierarchical.LLParams by `make configs`: edit the dataclass, not this file
plugin: hierarchical
connector: ${connector}  # f_lin / f_S settings (config: ${connector})
surface_transit: true  # T edges: let the tour slide over surface it has already cleaned (a chain of A/B, E/F edges) instead of lifting off where no Hamiltonian path exists (ours; false = the paper)
eps: 0.001  # ε of the constants B_1..3 [cost units]
planner: ${liftoff}  # the lift-off planner (config: ${liftoff})
seed: 0  # base seed of the planner calls (each pair gets its own seed)
liftoffs: all  # lift-off candidates planned: all = every candidate first (the paper; default, since one LL-GTSP solve costs 82 s on Test 2 and the lazy rounds need many); lazy = only those the tour uses (#22)
lazy_max_rounds: 60  # lazy: solve/plan rounds before every candidate left is planned (Test 2's HL at 17°: 29)
lazy_batch: 1  # lazy: with a lift-off the tour needs, plan this many of its best unplanned alternatives (same pair of components / pieces); 1 = only it (fastest measured: default scene HL 100 s at 1, 183 s at 4)
solver: ${tour_gtsp}  # GTSP solver of the lazy rounds, the one the tour node uses (config: ${tour_gtsp})
beta: 10.0  # β of the isoline term Δφ = β|φ_i − φ_j| (paper: 10 isoline, 0 uniform)
exemplar_edges: true  # also join the guide's exemplar nodes by their HL A/B connections (E/F edges between non-neighbours; ours, false = the paper)
island_rounds: 8  # rounds that propagate the main piece's configurations into points the guide's families leave as islands, with IK collision repair (ours; 0 = the paper: the guide's family only)
island_tilt: 0.1  # in the island walks, the collision repair may tilt the tool axis within |σ_t·n + 1| ≤ this (< τ_o; 0 = axis exactly −n)
island_seed_hops: 2  # an island point that no walk from its neighbours reaches is tried from main-piece nodes up to this many point edges away (1 = neighbours only)
island_outward: true  # an island point that no walk from the main piece reaches is walked out of, from its nodes into its main-piece neighbours (ours; false = inward walks only)
min_piece_points: 3  # surface pieces (E/F-connected) of fewer points of their own (points no main piece holds) are not covered: each would cost a touch-down, two lift-offs, for a spot of one tool disk (two points h apart fit under it; ours; 1 = cover every point, the paper)
cover_nodes_only: true  # offer the tour only the nodes of the fewest surface pieces that hold every point: a node elsewhere can only add a lift-off (ours; false = every node, the paper)
piece_liftoff_pairs: 4  # lift-off candidates planned between every two surface pieces left after the island continuation (nearest pairs in ‖ξ_i − ξ_j‖_A; ours; 0 = the paper: guide lift-offs only)
liftoff_retries: 1  # planner attempts with other seeds for a lift-off candidate whose first call spent its budget of states checked; 0 = one call each
max_liftoff_pairs: 16  # planner calls per guide lift-off: the point pairs with the smallest ‖ξ_i − ξ_j‖_A; 0 = all pairs (paper)
turn_cost: none  # none = eq. (7) (the paper); headings = a direction-expanded LL-GTSP: every node split into turn_headings copies, surface edges pay turn_weight for turning away from a copy's heading (ours, #27; plugins/ll_graph/turns.py)
turn_headings: 4  # headings per node with turn_cost = headings: ±isoline tangent, ±φ gradient at 4; evenly spaced between them above
turn_weight: 3.0  # γ: cost of a reversal at each end of a surface edge with turn_cost = headings [cost units, as ‖Δξ‖_A]; ∝ the angle past turn_free_deg
turn_free_deg: 10.0  # deviation from a heading that costs nothing (turn_cost = headings) [deg]
f_tier: true  # F edges in their own tier above every E path (eq. 7, the paper); false = priced with E (both are contact moves), so a tour takes one F edge along its row rather than a detour of E edges (ours, #27)
