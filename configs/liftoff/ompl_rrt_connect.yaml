plugin: ompl_rrt_connect
max_states_checked: 200000          # budget of one RRT-Connect solve: configurations checked; no path by then = failure
simplify_max_states_checked: 100000 # budget of the PathSimplifier (it stops earlier when it converges)
safety_time_s: 120.0                # wall-clock safety net per query [s]: fails the node, never decides a result
seed: 0                             # combined with the seed of each plan() call
range: 0.0                          # RRT-Connect extension length in C-space (0 = OMPL default)
simplify: true                      # OMPL PathSimplifier through the batched motion validator
