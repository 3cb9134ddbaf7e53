# hl_graph/hierarchical: HL-GTSP: groups = IK families at exemplars; cases A–D; one RRT path per lift-off cluster pair.
# Params of the stages that connect configurations: the connector, ε, the planner, seeds.
# generated from propcover.plugins.hl_graph.hierarchical.HLParams by `make configs`: edit the dataclass, not this file
plugin: hierarchical
connector: ${connector}  # f_lin / f_S settings (config: ${connector})
surface_transit: true  # T edges: let the tour slide over surface it has already cleaned (a chain of A/B, E/F edges) instead of lifting off where no Hamiltonian path exists (ours; false = the paper)
eps: 0.001  # ε of the constants B_1..3 [cost units]
planner: ${liftoff}  # the lift-off planner (config: ${liftoff})
seed: 0  # base seed of the planner calls (each pair gets its own seed)
liftoffs: lazy  # lift-off candidates planned: lazy = only those the GTSP tour uses, costed by a lower bound until planned (ours, #22); all = every candidate first (the paper)
lazy_max_rounds: 60  # lazy: solve/plan rounds before every candidate left is planned (Test 2's HL at 17°: 29)
lazy_batch: 1  # lazy: with a lift-off the tour needs, plan this many of its best unplanned alternatives (same pair of components / pieces); 1 = only it (fastest measured: default scene HL 100 s at 1, 183 s at 4)
solver: ${gtsp}  # GTSP solver of the lazy rounds, the one the next node uses (config: ${gtsp})
tau_c_m: ${paper.tau_c_m}  # τ_C: max exemplar distance of a cross-component lift-off [m]
max_cross_pairs: 12  # planner calls per pair of components: the cluster pairs within τ_C with the smallest ‖ξ̄_i − ξ̄_j‖_A; 0 = all (paper)
