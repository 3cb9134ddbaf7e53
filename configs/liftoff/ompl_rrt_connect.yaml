# liftoff/ompl_rrt_connect: RRT-Connect from OMPL (the paper's planner), budgeted, seeded, simplified.
# The base class of the class hierarchy.
#
# When called, it accepts no arguments and returns a new featureless
# instance that has no instance attributes and cannot be given any.
# generated from propcover.plugins.liftoff.ompl_rrt_connect.RRTConnectParams by `make configs`: edit the dataclass, not this file
plugin: ompl_rrt_connect
max_states_checked: 200000  # budget of one RRT-Connect solve: configurations the collision checker may evaluate; no path by then = failure
simplify_max_states_checked: 100000  # budget of the PathSimplifier on a found path (it stops earlier when it converges)
safety_time_s: 120.0  # wall-clock safety net per query [s]: reaching it fails the node (SafetyTimeExceeded); it never decides a result
seed: 0  # base seed, combined with the seed of each plan() call
range: 0.0  # RRT-Connect extension length in C-space (0 = OMPL default)
simplify: true  # shortcut and reduce the path with OMPL's PathSimplifier
retract_m: 0.0  # first back the tool off the surface by this along its axis, plan between the backed-off configurations, approach at the end [m] (0 = off, the paper; for arms in concave parts: see docs/examples.md)
