# sampler/targets: the user's target points or poses (CSV), projected onto the surfaces to clean
# Target points or poses from a CSV file, projected onto the surfaces to clean.
# generated from propcover.plugins.sampler.targets.TargetsParams by `make configs`: edit the dataclass, not this file
plugin: targets
path: ''  # CSV of targets: pose rows (time,target-POS_X..Z,target-ROT_X..W) or x,y,z[,nx,ny,nz]
units_scale: 1.0  # multiplies the file's positions into metres (0.001 for mm)
pose_axis: z  # pose files: the tool axis pointing into the surface
max_offset_m: 0.005  # refuse a target farther than this from every surface [m]
max_normal_angle_deg: 60.0  # refuse a given normal / pose axis more than this off the mesh normal
spacing_m: 0.0  # h: nominal spacing [m] for the connectivity radii; 0 = the median nearest-neighbour distance of the targets
refine_edge_factor: 0.25  # φ mesh refinement: max edge = this × h
heat_t_coef: 1.0  # heat-method time step factor (potpourri3d t_coef)
heat_robust: false  # potpourri3d robust heat method (intrinsic Delaunay), for poor meshes
crease_angle_deg: 60.0  # normals smoothed only over faces within this angle
rim_tol_m: 0.0002  # a point this close to a face across a crease is on a sharp rim [m]
rim_inset_m: 0.001  # a rim point is moved this far onto one face [m]
tau_p_m: ${paper.tau_p_m}  # τ_p of the run: the file's must not be stricter [m]
tau_o: ${paper.tau_o}  # τ_o of the run: the file's must not be stricter
