plugin: sdf_grid
spacing_m: 0.02          # grid spacing h [m]
bounds_min: []           # empty: the obstacle meshes' bounding box padded by padding_m
bounds_max: []
padding_m: 1.0
max_nodes: 40000000
motion_step_m: 0.02      # max robot-sphere travel between checked states of a motion [m]
motion_min_step_m: 0.0025
planning_margin_m: 0.002  # δ: planned states keep d_O > δ and clearance ≥ d_safe + δ [m]
occupancy_rays: 3
validation_points: 4000
seed: 0
fine_spacing_m: 0.004    # finer grid over the surfaces (tool spheres in contact are certified by it); 0 = none
fine_padding_m: 0.08
fine_max_nodes: 16000000
