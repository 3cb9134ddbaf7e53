# Isoline sampler (paper III-A a): points at spacing h along geodesic isolines φ = j·h_iso.
# The paper uses h = h_iso = r_t = 0.05 m. On our B-series blade (scene/bseries_rudder defaults:
# D = 0.8 m, EAR 0.5, both faces of a blade = one surface, 0.177 m²) h = 0.05 m gives 76 points
# per blade (228 for three); h = 0.035 m gives 152 per blade (456 for three), the order of the
# paper's Test 1a (148 on one blade) and Test 2 (442 on three): use spacing_m: 0.035 for that.
plugin: isoline
spacing_m: 0.05            # h [m] along each isoline (paper: r_t); 0.035 → paper's point count
isoline_spacing_m: null    # φ step between isolines [m]; null = spacing_m
refine_edge_factor: 0.25   # heat-method mesh: max edge = 0.25·min(h, h_iso)
heat_t_coef: 1.0           # potpourri3d heat-method time step factor
heat_robust: false        # potpourri3d robust mode (intrinsic Delaunay) for poor meshes
min_separation_factor: 0.5 # no two same-side points closer than 0.5·h
include_root: true         # sample the root isoline φ = 0 as the paper does
crease_angle_deg: 60.0     # normals from the face a point lies on, smoothed only within 60° (as verify does)
rim_tol_m: 0.0002          # a point within 0.2 mm of a face across a crease is on a sharp rim ...
rim_inset_m: 0.001         # ... and is moved 1 mm onto one face (geodesic.face_normals)
