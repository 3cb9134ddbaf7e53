plugin: ompl_rrt_connect
time_limit_s: 2.0        # OMPL solve time limit per query [s]
seed: 0                  # combined with the seed of each plan() call
range: 0.0               # RRT-Connect extension length in C-space (0 = OMPL default)
simplify: true           # OMPL PathSimplifier.simplifyMax through the batched motion validator
