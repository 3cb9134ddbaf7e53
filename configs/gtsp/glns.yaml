# GLNS-style adaptive large neighbourhood search (see plugins/gtsp/glns.py)
plugin: glns
seed: 0
max_iterations: 0      # 0 = 400 · number of sets
stall_iterations: 0    # 0 = 100 · number of sets
time_limit_s: 60.0     # wall-clock safety limit [s]; null = none
max_removal_fraction: 0.3
max_removals: 50
temperature_start: 0.003
temperature_end: 1.0e-05
local_search_gap: 0.05
segment_iterations: 100
reaction: 0.2
noise: 0.1
