# E_c from an Open3D ball-pivoting reconstruction, run per surface (paper III-A b).
plugin: ball_pivoting
radius_factors: [0.75, 1.0, 1.5]  # ball radii × h
max_edge_factor: 2.0              # drop reconstructed edges longer than 2·h
patch_max_points: 3               # BPA pieces of ≤ 3 points (thin blade edges) get fan edges ...
patch_neighbours: 3               # ... to their 3 nearest same-side points (reported)
bridge_components: true           # join BPA pieces of one surface by their closest pair (reported)
bridge_factor: 2.0                # patch and bridge edges are at most 2·h long
max_normal_angle_deg: 60.0         # drop edges around the rim (normals > 60° apart, the crease angle): no disk-tool motion follows them; 180 = paper
