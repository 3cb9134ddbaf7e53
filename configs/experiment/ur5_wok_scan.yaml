# @package _global_
# The fixed-base example from a scan instead of the mesh: examples/ur5_wok/scan.xyz (the wok
# sampled 3 mm apart with σ = 2 mm noise and 50 stray points) reconstructed by scene=point_cloud.
# From the repository's root:  propcover run +experiment=ur5_wok_scan   (docs/examples.md)
defaults:
  - override /scene: point_cloud
  - override /robot: urdf
  - override /sampler: targets
scene:
  path: examples/ur5_wok/scan.xyz
  objects:
    - {name: wok, role: surface, min: [0.3, -0.05, -0.16], max: [0.6, 0.25, -0.09], toward: [0.45, 0.1, 0.5]}
  rest: drop      # stray points: not an object
  no_go:
    - {name: table, type: halfspace, normal: [0, 0, -1], offset: 0.16}
robot:
  urdf_path: examples/ur5_wok/ur5_cleaner.urdf
  floating_base: false
  vehicle_frame: base_link
  tool_frame: tool_link
  tool_radius_m: 0.03
  home: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
  joint_vel: [1.0, 1.0, 1.0, 1.5, 1.5, 1.5]
  joint_acc: 1.0
  cover_tolerance_m: 0.01
sampler:
  path: examples/ur5_wok/targets.csv
  pose_axis: z
paper:
  tau_c_m: 0.3
