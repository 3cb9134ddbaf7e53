# C-space path Ξ from the LL tour (paper III-D end): E/F/G pieces stored, H edges planned.
plugin: default
planner: ompl_rrt_connect
planner_params: {}
seed: 0
retries: 2                # extra attempts (other seeds) for a failed H lift-off
