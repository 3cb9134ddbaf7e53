# ik/batched_dls: fast IK (batched damped least squares), same checks as casadi_ipopt
plugin: batched_dls
m_sam: 100
seed: 0
a: 0.5
tau_p_m: 0.005
tau_o: 0.2
dup_tol: 0.05
A_diag: []
base_weight: 0.001
iters: 60
polish_iters: 15
damping: 0.001
null_gain: 0.5
max_step: 0.15
