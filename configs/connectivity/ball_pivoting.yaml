# E_c from an Open3D ball-pivoting reconstruction, run per surface (paper III-A b).
plugin: ball_pivoting
radius_factors: [0.75, 1.0, 1.5]  # ball radii × h
max_edge_factor: 2.0              # drop reconstructed edges longer than 2·h
bridge_components: true           # join BPA pieces of one surface by their closest pair (reported)
bridge_factor: 2.0                # ... if that pair is within 2·h
