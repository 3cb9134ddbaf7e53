# ik/casadi_ipopt: paper-faithful IK (CasADi + IPOPT), paper III-B; a is assumed
plugin: casadi_ipopt
m_sam: 100
seed: 0
a: 0.5
tau_p_m: 0.005
tau_o: 0.2
dup_tol: 0.05
A_diag: []
base_weight: 0.001
max_iter: 100
