# @package _global_
# Paper Test 1a (Sec. IV, Table I): one blade, isoline sampling, isoline-alignment cost β = 10,
# over 10 equally spaced rudder angles in ±30°:  propcover run -m +experiment=test1a
defaults:
  - override /hydra/launcher: joblib   # one job per core (n_jobs: -1); they share the cache
  - override /sampler: isoline
scene:
  blades: [0]                # the blade in front of the rudder
sampler:
  spacing_m: 0.035           # gives the paper's point count (148 on one blade)
ll_graph:
  beta: 10.0
hydra:
  sweeper:
    params:
      scene.rudder_angle_deg: -30,-23.333,-16.667,-10,-3.333,3.333,10,16.667,23.333,30
