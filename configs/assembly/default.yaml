# C-space path Ξ from the LL tour (paper III-D end): E/F/G pieces stored, H edges planned.
plugin: default
planner: ${liftoff}       # the lift-off planner: the liftoff group (liftoff=straight_shortcut, liftoff.seed=3)
seed: 0
retries: 2                # extra attempts (other seeds) for a failed H lift-off
liftoff_restarts: 2       # extra planner calls per lift-off the tour uses; shortest after shortening kept (ours; 0 = paper)
shorten: {}               # partial shortcuts on tool travel (liftoff.shorten); {attempts: 0} = planner's path as is
