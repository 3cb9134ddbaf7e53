# Affinity propagation on eq. (1) (paper III-A c); clusters are split to be connected in E_c.
plugin: affinity_propagation
w_s: 0.1             # weight of the normal angle [m/rad]
tau: 50.0            # diagonal = τ-th percentile of each row (larger τ → more exemplars)
scope: all           # all points together (paper) | surface (each surface alone)
damping: 0.7
max_iter: 1000
convergence_iter: 30
random_state: 0
