# propcover main config. Each stage family is a config group (configs/<family>/<plugin>.yaml)
# that selects a registered plugin with `plugin: <name>` and sets its params.
defaults:
  - pipeline: paper
  - scene: bseries_rudder
  - robot: uvms
  - collision: sdf_grid
  - sampler: isoline
  - connectivity: ball_pivoting
  - clusterer: affinity_propagation
  - ik: batched_dls
  - hl_graph: hierarchical
  - ll_graph: hierarchical
  - gtsp: lkh_noon_bean       # the guide's solver (and the HL lazy rounds')
  - tour_gtsp: lkh_noon_bean  # the LL tour's solver (configs/tour_gtsp/; lkh_warm: the fast budget)
  - window_gtsp: lkh_noon_bean  # the solver of each window when tour_gtsp=windowed (configs/window_gtsp/)
  - liftoff: ompl_rrt_connect
  - connector: default
  - assembly: default
  - timeparam: toppra
  - verify: default
  - simulate: none
  - playback: default
  - _self_

# The paper's planner parameters (Sec. IV) that several stages use: change them here; the
# ik, connector and verify groups read them through ${paper.*}.
paper:
  m_sam: 100        # M_sam: arm seeds per exemplar
  tau_p_m: 0.005    # τ_p: tool position tolerance [m]
  tau_o: 0.2        # τ_o: tool orientation tolerance on |σ_t·n + 1|
  n_lin: 2          # N_lin: checked states of a linear connection
  tau_c_m: 1.0      # τ_C: exemplar distance for lift-offs between components [m]

cache:
  root: ${oc.env:PROPCOVER_CACHE,cache}   # shareable between jobs of a sweep
executor:
  kind: process      # serial | process | ray
  workers: 2         # not part of any cache key
  address: null      # ray only
until: null          # run only this node and what it needs
skip_missing: false  # run the part of the pipeline whose plugins exist, list the rest
record: true         # write run.rrd (rerun)
progress: true

hydra:
  help:
    app_name: propcover run
    header: |
      propcover run: coverage motion planning for UVMS propeller cleaning (the paper's pipeline).
      Pick a plugin per stage family (group=option), change any param (key=value), sweep with -m.
      Examples: `propcover run sampler=uniform`, `propcover run until=clusters`,
      `propcover run -m +experiment=test1a`. Each run writes runs/<date>/<time>/ (run.json, run.rrd).
    footer: |
      Docs: README.md, docs/architecture.md, docs/outputs.md; list plugins and params with `propcover plugins -v`.
  run:
    dir: runs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}
  sweep:
    dir: runs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    sweep_status:   # fails `propcover run -m` when any job failed
      _target_: propcover.core.app.SweepStatus
