# GLNS-style adaptive large neighbourhood search (see plugins/gtsp/glns.py)
plugin: glns
seed: 0
max_iterations: 0      # 0 = 400 · number of sets
stall_iterations: 0    # 0 = max(100 · number of sets, 6 trials)
safety_time_s: 1800.0  # wall-clock safety net [s]: fails the node (the iteration budgets decide); null = none
max_removal_fraction: 0.3
max_removals: 50
trial_iterations_per_set: 30
temperature_start: 0.15   # in units of the tour's average edge cost
temperature_end: 1.0e-04
local_search_gap: 0.05
segment_iterations: 100
reaction: 0.2
noise: 0.5
