# @package _global_
# Paper Test 2: all three blades, isoline sampling, β = 10, lift-offs between components:
#   propcover run -m +experiment=test2
defaults:
  - override /hydra/launcher: joblib   # one job per core (n_jobs: -1); they share the cache
  - override /sampler: isoline
scene:
  blades: [0, 1, 2]
sampler:
  spacing_m: 0.035
ll_graph:
  beta: 10.0
hydra:
  sweeper:
    params:
      scene.rudder_angle_deg: -30,-23.333,-16.667,-10,-3.333,3.333,10,16.667,23.333,30
