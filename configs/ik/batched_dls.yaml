# ik/batched_dls: Fast IK: batched damped least squares over all seeds/targets of a cluster at once.
# Params both IK plugins share (paper III-B; ``a`` and the rest beyond M_sam are ours).
#
# Yaw chart: exemplar solutions have yaw in [c − π, c + π), c = yaw_center_rad, so equivalent
# headings never sit on two branches 2π apart (a C-space line between them would spin the
# vehicle); c = π puts the cut at yaw = 0 (facing aft from forward of the propeller, in the
# hull no-go region), where no solution lives. Tool spin: the wrist roll moves neither k_t nor
# σ_t; seeded at random it would make families differ by up to 6 rad for nothing. Neighbour
# seeding (ours): default scene, rudder 0°: 1 round gives 7 lift-offs (8 surface pieces), 0
# gives 9 (10), for +70 s of HL checks. Tilt: tilt 0.05 keeps 6 more root points (60 → 54
# removed) for 10× the IK time and 1.8× the families, so it is off.
# generated from propcover.plugins.ik.stages.DLSIKParams by `make configs`: edit the dataclass, not this file
plugin: batched_dls
m_sam: ${paper.m_sam}  # M_sam: arm seeds sampled at each exemplar
seed: 0  # seed of Q_sam
a: 0.5  # fraction of exemplar solutions that must reach every cluster point
tau_p_m: ${paper.tau_p_m}  # τ_p: tool position tolerance [m]
tau_o: ${paper.tau_o}  # τ_o: tolerance on |σ_t·n + 1|
dup_tol: 0.05  # near-duplicate threshold: wrapped ∞-norm of Δξ [m | rad]
A_diag: []  # diagonal of A in ‖ξ − ξ^k‖_A (empty: identity)
base_weight: 0.001  # weight of the vehicle DOFs in J = ‖q − q_sam‖ (regularisation)
yaw_center_rad: 3.141592653589793  # centre c of the yaw window [c − π, c + π) of the exemplar solutions [rad]
fix_tool_spin: true  # seed the tool-spin joint (moves neither k_t nor σ_t) at mid-range
neighbour_rounds: 1  # rounds of seeding each cluster with its E_C neighbours' exemplar solutions (0 = Q_sam seeds only, as the paper)
neighbour_gap: 0.5  # neighbour seeding uses only the neighbours' solutions farther than this ‖Δξ‖_A from every family of the cluster (those without a continuation there; 0 = all)
max_families: -1  # families per cluster at most, the farthest apart kept (HL pairs grow with their square); -1 = by the DOF count: 16 for robots of ≤ 6 DOF (at most 16 IK branches), no cap beyond; 0 = no cap
tilt: 0.0  # solutions in collision are repaired with the tool axis tilted within |σ_t·n + 1| ≤ tilt (≤ τ_o; 0 = the paper's exact normal, eq. 2c)
iters: 60  # Gauss-Newton iterations with the null-space objective
polish_iters: 15  # final iterations on the task only
damping: 0.001  # λ of the damped pseudo-inverse
null_gain: 0.5  # gain of the pull toward the objective's reference
max_step: 0.15  # cap on the largest |Δξ_i| per iteration [m | rad]
