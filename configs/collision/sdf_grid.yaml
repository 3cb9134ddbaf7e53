# collision/sdf_grid: precomputed signed distance field on a grid (Open3D), trilinear lookup
# Params both collision plugins share: motion checking and the planning margin.
# generated from propcover.plugins.collision.sdf_grid.SdfGridParams by `make configs`: edit the dataclass, not this file
plugin: sdf_grid
motion_step_m: 0.02  # Δ: max robot-sphere travel between checked states of a motion [m]
motion_min_step_m: 0.0025  # finest Δ of the adaptive motion check [m] (discrete below)
planning_margin_m: 0.002  # planned states keep d_O > δ and clearance ≥ d_safe + δ [m] (absorbs the trajectory spline's deviation from the checked path)
spacing_m: 0.02  # grid spacing h [m]; trilinear error is below h
bounds_min: []  # workspace box lower corner [m]; empty = meshes' bbox − padding_m
bounds_max: []  # workspace box upper corner [m]; empty = meshes' bbox + padding_m
padding_m: 1.0  # padding of the automatic workspace box around the meshes [m]
max_nodes: 40000000  # refuse grids with more nodes than this (memory guard)
occupancy_rays: 3  # rays per inside test (odd; majority vote against edge hits)
validation_points: 4000  # random points on which the grid error is measured
seed: 0  # seed of the validation points
fine_spacing_m: 0.004  # spacing of the finer grid over the surfaces [m]; 0 = none (its error bound √3/2·h decides which tool spheres need an exact mesh query in contact)
fine_padding_m: 0.08  # the fine grid covers the surfaces' bounding box padded by this [m]
fine_max_nodes: 16000000  # refuse fine grids with more nodes than this (memory guard)
storage: auto  # grid storage: dense = every node; blocks = only blocks near the obstacles (a narrow band; elsewhere a certified bound per block, for ship-size scenes); auto = blocks for a grid above max_nodes / fine_max_nodes, dense otherwise (every scene that fits is unchanged)
block_cells: 8  # blocks: cells per block edge
narrow_band_m: 0.2  # blocks: the coarse grid stores every block that may be within this of an obstacle surface [m] (above the largest robot sphere, 0.11 m for robot/uvms, plus the exact band: elsewhere the bounds decide alone)
fine_band_m: 0.05  # blocks: the fine grid stores the blocks within this of a surface [m]; elsewhere the coarse grid answers
