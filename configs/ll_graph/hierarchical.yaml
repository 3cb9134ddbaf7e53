# LL-GTSP of eq. (7) (paper III-D): one GTSP set per point; its node is the guide's IK family
# (and, at island points, continuations of their neighbours' configurations: island_rounds).
plugin: hierarchical
n_lin: ${paper.n_lin}                  # N_lin (paper)
tau_p_m: ${paper.tau_p_m}            # τ_p [m]
tau_o: ${paper.tau_o}                # τ_o
a_weights: []             # diag(A); [] = identity
motion_check: true
contact_check: true       # (4a)/(4b) densely along each segment (+ the surface mesh when wired), beyond eq. (4)
contact_step_m: 0.002     # dense contact check: ≤ 2 mm of tool travel between checked states
contact_step_rad: 0.02    # ... and ≤ 0.02 rad of tool-axis turn
edge_tol_m: 0.0002        # as verify: faces within 0.2 mm span a sharp edge's normal cone
crease_angle_deg: 60.0    # as verify: normals smoothed within 60°
ik_solver: dls
surface_transit: true     # T edges: slide over cleaned surface instead of a lift-off (ours; false = paper)
eps: 0.001                # ε of B_LL,1..3
planner: ${liftoff}       # the lift-off planner: the liftoff group (liftoff=straight_shortcut, liftoff.seed=3)
seed: 0
beta: 10.0                # β of Δφ (paper: 10 for isoline sampling, 0 for uniform)
exemplar_edges: true      # the HL A/B connections between the guide's exemplars are E/F edges too (ours; false = paper)
island_rounds: 8          # propagate the main piece's configurations into island points, with IK collision repair (ours; 0 = paper)
island_tilt: 0.1          # the walks' collision repair may tilt the tool axis within |σ·n + 1| ≤ 0.1 (< τ_o; 0 = exact axis)
island_seed_hops: 2       # islands no neighbour's walk reaches are tried from main-piece nodes 2 point edges away
island_outward: true      # ... and walked out of, from their nodes into main-piece neighbours (ours; false = inward only)
min_piece_points: 2       # pieces of fewer points are not covered: each would cost two lift-offs (ours; 1 = paper)
cover_nodes_only: true    # only the nodes of the fewest pieces holding every point go to the tour (ours; false = paper)
piece_liftoff_pairs: 4    # lift-off candidates between every two surface pieces left (ours; 0 = paper)
max_liftoff_pairs: 16     # planner calls per guide lift-off (nearest pairs in ‖ξ_i − ξ_j‖_A); 0 = all
liftoff_retries: 1        # planner attempts with other seeds for a candidate whose first call spent its budget
