# Uniform (Poisson-disk / blue-noise) sampler: the paper's Test 1b baseline of comparable density.
# Density ≈ 1/h² (the isoline grid's) with r = 0.83·h; φ is still computed for metrics.
plugin: uniform
spacing_m: 0.05            # h [m]: use the same value as the isoline sampler for Test 1b
radius_factor: 0.83        # Poisson-disk radius r = 0.83·h
candidates_per_disk: 30.0  # candidate density for the dart throwing
refine_edge_factor: 0.25   # heat-method mesh: max edge = 0.25·h
heat_t_coef: 1.0
heat_robust: false        # potpourri3d robust mode (intrinsic Delaunay) for poor meshes
seed: 0
crease_angle_deg: 60.0     # normals from the face a point lies on, smoothed only within 60° (as verify does)
rim_tol_m: 0.0002          # a point within 0.2 mm of a face across a crease is on a sharp rim ...
rim_inset_m: 0.001         # ... and is moved 1 mm onto one face (geodesic.face_normals)
