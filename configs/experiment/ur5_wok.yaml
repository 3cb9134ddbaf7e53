# @package _global_
# Fixed-base example: a UR5-class arm (examples/ur5_wok/ur5_cleaner.urdf, primitive collision
# geometry) cleans the inside of a wok from a target file. Run from the repository's root:
#   propcover run +experiment=ur5_wok
# (docs/examples.md). No vehicle, so no clearance (2e); the arm's non-adjacent links are kept
# apart (self-collision) by the planner and checked exactly by the verifier.
defaults:
  - override /scene: files
  - override /robot: urdf
  - override /sampler: targets
scene:
  surfaces:
    - {path: examples/ur5_wok/wok.stl, name: wok, root: largest}   # φ from the rim
  no_go:
    - {name: table, type: halfspace, normal: [0, 0, -1], offset: 0.16}   # the table top z = −0.16 m
robot:
  urdf_path: examples/ur5_wok/ur5_cleaner.urdf
  floating_base: false
  vehicle_frame: base_link
  tool_frame: tool_link
  tool_radius_m: 0.03
  home: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # tool 0.43 m above the wok, pointing down
  joint_vel: [1.0, 1.0, 1.0, 1.5, 1.5, 1.5]   # cleaning speeds, below the URDF's 3.15 rad/s
  joint_acc: 1.0
  cover_tolerance_m: 0.01   # the spheres reach ≤ 1 cm past each link cylinder (183 spheres)
sampler:
  path: examples/ur5_wok/targets.csv   # 71 target poses, tool z into the surface
  pose_axis: z
paper:
  tau_c_m: 0.3     # τ_C scaled to the wok (0.25 m across)
