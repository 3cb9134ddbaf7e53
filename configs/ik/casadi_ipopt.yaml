# ik/casadi_ipopt: paper-faithful IK (CasADi + IPOPT), paper III-B; a is assumed
plugin: casadi_ipopt
m_sam: ${paper.m_sam}
seed: 0
a: 0.5
tau_p_m: ${paper.tau_p_m}
tau_o: ${paper.tau_o}
dup_tol: 0.05
A_diag: []
base_weight: 0.001
# Yaw chart: exemplar solutions are represented with yaw in [c - pi, c + pi), c = yaw_center_rad,
# so equivalent headings never sit on two branches 2*pi apart (a C-space line between them would
# spin the vehicle). c = pi puts the cut at yaw = 0 (vehicle facing aft, +x, i.e. forward of the
# propeller, inside the hull no-go region), where no solution lives; the propeller scenes' headings
# cluster around yaw = pi (facing forward from aft/beside the propeller). Must lie in the robot's yaw limits.
yaw_center_rad: 3.141592653589793
# The tool-spin joint (UVMS: wrist roll axis_b) moves neither k_t nor sigma_t: seeding it at random
# would make families differ by up to 6 rad for no reason; seed it at mid-range instead.
fix_tool_spin: true
# Extra exemplar seeds (beyond the paper's Q_sam): each cluster is also seeded with its E_C
# neighbours' exemplar solutions and keeps those that reach all its points, so neighbouring
# clusters share continuous families. 0 = the paper's Q_sam seeding only. Default scene (rudder 0°,
# 6 components): 1 round gives 7 lift-offs (8 surface pieces), 0 gives 9 (10), for +70 s of HL checks.
neighbour_rounds: 1
neighbour_gap: 0.5         # ... only from neighbour solutions farther than this (‖Δξ‖_A) from all of the cluster's families
# Tilted repair of solutions in collision (|σ_t·n + 1| ≤ tilt, ≤ τ_o; 0 = the paper's exact normal). Default scene:
# tilt 0.05 keeps 6 more root points (60 → 54 removed) for 10× the IK time and 1.8× the families (HL pairs).
tilt: 0.0
max_iter: 100
