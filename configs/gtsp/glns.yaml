# gtsp/glns: GLNS-style adaptive large neighbourhood search with exact node re-optimisation
# GLNS-style large neighbourhood search: seed, iteration budgets, annealing, removals.
# generated from propcover.plugins.gtsp.stages.GLNSParams by `make configs`: edit the dataclass, not this file
plugin: glns
seed: 0  # RNG seed
max_iterations: 0  # iteration bound; 0 = 400 · number of sets
stall_iterations: 0  # stop after this many iterations without a new best; 0 = max(100 · number of sets, 6 trials)
safety_time_s: 1800.0  # wall-clock safety net [s]: reaching it fails the node; the iteration budgets decide the tour; null = none
max_removal_fraction: 0.3  # largest share of sets removed per iteration
max_removals: 50  # largest number of sets removed per iteration
trial_iterations_per_set: 30  # a trial anneals over this many iterations per set (at least 150); then cold/warm restart
temperature_start: 0.15  # annealing temperature at a trial's start, in units of the tour's average edge cost
temperature_end: 0.0001  # annealing temperature at a trial's end (same units)
local_search_gap: 0.05  # move-opt on trials within this relative gap of the best
segment_iterations: 100  # iterations between adaptive-weight updates
reaction: 0.2  # adaptive-weight reaction factor
noise: 0.5  # insertion noise amplitude / median edge cost
