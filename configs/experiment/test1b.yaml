# @package _global_
# Paper Test 1b: the same blade, uniform (Poisson-disk) sampling of comparable density, β = 0
# (the strategy of JTSP / H-JTSP):  propcover run -m +experiment=test1b
defaults:
  - override /hydra/launcher: joblib   # one job per core (n_jobs: -1); they share the cache
  - override /sampler: uniform
scene:
  blades: [0]
sampler:
  spacing_m: 0.035
ll_graph:
  beta: 0.0
hydra:
  sweeper:
    params:
      scene.rudder_angle_deg: -30,-23.333,-16.667,-10,-3.333,3.333,10,16.667,23.333,30
