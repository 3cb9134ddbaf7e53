# @package _global_
# The default scene from a scan instead of its meshes: a simulated laser scan of the propeller,
# hub and rudder (σ = 2 mm noise, 3–5 mm spacing, holes, strays, scanner normals) reconstructed
# by scene=point_cloud. Write the cloud first (from the repository's root):
#   python -m propcover.plugins.scene.simulated_scan --out scan/propeller.xyzn
#   propcover run +experiment=propeller_scan
# bench/bench_point_cloud.py --scene propeller plans this and the mesh run and compares them.
defaults:
  - override /scene: point_cloud
scene:
  path: scan/propeller.xyzn
  objects:
    # the hub and shaft: a cylinder on the shaft axis just wider than the hub (r = 72 mm)
    - {name: hub, role: obstacle, center: [-0.21, 0.0, 0.0], axis: [1, 0, 0], radius: 0.08, length: 0.9}
    # the rudder, at any angle in ±30°, aft of the propeller's aft-most point (x = 0.21 m)
    - {name: rudder, role: obstacle, min: [0.3, -0.5, -0.6], max: [1.3, 0.5, 0.8]}
  rest_surfaces: 3  # the three blades: what is left, clustered
  rest: drop        # stray points
  sides: 2          # a blade's pressure and suction faces, open at the hub
  smooth_neighbours: 64      # blade faces: triangle normals within 1.9° of the true (median; 32 and 2x: 4.2°)
  surface_spacing_factor: 3  # 9 mm triangles: the 5 cm disk lies flat on them
  no_go:            # the vessel's, as scene=bseries_rudder states them
    - {name: hull_behind_propeller, type: halfspace, normal: [-1, 0, 0], offset: 0.38}
    - {name: above_rudder, type: halfspace, normal: [0, 0, 1], offset: 0.85}
