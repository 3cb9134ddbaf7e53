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
