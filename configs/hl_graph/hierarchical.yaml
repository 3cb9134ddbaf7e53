# HL-GTSP of eq. (6) (paper III-C): groups = IK families at the exemplars.
plugin: hierarchical
n_lin: ${paper.n_lin}                  # N_lin (paper)
tau_p_m: ${paper.tau_p_m}            # τ_p [m] (paper 0.5 cm)
tau_o: ${paper.tau_o}                # τ_o (paper)
a_weights: []             # diag(A); [] = identity (paper A = I)
motion_check: true        # also certify each linear segment at the collision resolution
contact_check: true       # (4a)/(4b) densely along each segment (+ the surface mesh when wired), beyond eq. (4)
contact_step_m: 0.002     # dense contact check: ≤ 2 mm of tool travel between checked states
contact_step_rad: 0.02    # ... and ≤ 0.02 rad of tool-axis turn
edge_tol_m: 0.0002        # as verify: faces within 0.2 mm span a sharp edge's normal cone
crease_angle_deg: 60.0    # as verify: normals smoothed within 60°
ik_solver: dls            # f_IK inside f_S: the IK family's batched DLS solver
surface_transit: true     # T edges: slide over cleaned surface instead of a lift-off (ours; false = paper)
eps: 0.001                # ε of B_HL,1..3
planner: ${liftoff}       # the lift-off planner: the liftoff group (liftoff=straight_shortcut, liftoff.seed=3)
seed: 0
tau_c_m: ${paper.tau_c_m}              # τ_C [m] (paper)
max_cross_pairs: 12       # planner calls per pair of components (nearest in ‖ξ̄_i − ξ̄_j‖_A); 0 = all
