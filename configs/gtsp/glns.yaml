# GLNS-style adaptive large neighbourhood search (see plugins/gtsp/glns.py)
plugin: glns
seed: 0
max_iterations: 0      # 0 = 400 · number of sets
stall_iterations: 0    # 0 = max(100 · number of sets, 6 trials)
time_limit_s: 60.0     # safety limit [s]; null = none
clock: wall            # what time_limit_s measures: wall | cpu (process CPU time)
max_removal_fraction: 0.3
max_removals: 50
trial_iterations_per_set: 30
temperature_start: 0.15   # in units of the tour's average edge cost
temperature_end: 1.0e-04
local_search_gap: 0.05
segment_iterations: 100
reaction: 0.2
noise: 0.5
