# scene/point_cloud: The workspace from a point cloud: cleaned, segmented into objects, reconstructed (Open3D).
# A scanned workspace: cloud file, cleaning, segmentation into objects, reconstruction.
# generated from propcover.plugins.scene.point_cloud.PointCloudSceneParams by `make configs`: edit the dataclass, not this file
plugin: point_cloud
path: ''  # point cloud file (.ply, .pcd, .xyz, .xyzn, .pts) in the world frame
units_scale: 1.0  # multiplies the file's coordinates into metres (0.001 for mm)
voxel_m: 0.0  # voxel downsampling size [m] (0 = keep every point)
outlier_neighbours: 20  # statistical outlier removal: neighbours per point (0 = off)
outlier_std: 2.0  # statistical outlier removal: drop points this many std above
normal_radius_m: 0.0  # normal estimation radius [m] (0 = 3 × median spacing)
objects: []  # objects by region: [{name, role: surface|obstacle, min: [x,y,z], max: [x,y,z] (a box) or center: [x,y,z], axis: [x,y,z], radius, length (a cylinder) or label: int (the points of that label), toward: [x,y,z] (the side to face), root, sides (surfaces)}]
label_field: label  # the per-point integer attribute an object's `label` selects (PLY / PCD attribute; text: the last column of x y z [nx ny nz] label)
planes: 0  # RANSAC planes (a floor, a wall, the hull) taken out of the points in no region before DBSCAN, largest first (seeded), each an open obstacle sheet plane_k or dropped (plane_role)
plane_distance_m: 0.0  # RANSAC inlier distance [m] (0 = 2 × median spacing)
plane_min_points: 200  # a plane with fewer inliers is not taken out (and no later one)
plane_role: obstacle  # what a plane becomes
rest: obstacles  # points in no region: DBSCAN clusters; those not made surfaces are obstacles, or dropped
rest_surfaces: 0  # the largest this many DBSCAN clusters of the rest are surfaces to clean (named surface_0, surface_1, ...)
sides: 1  # surfaces: 1 = one sheet seen from one side; 2 = both faces of a thin body (a blade), zipped along its edges, open where it meets another object (an object's own `sides` overrides)
root_gap_m: 0.0  # two-sided surfaces: boundary within this of another object's points is the root [m] (0 = 3 × median spacing)
two_sided_radius_m: 0.03  # two-sided surfaces without scanner normals: normals point away from the centroid of the points this near [m] (more than the body's thickness)
dbscan_eps_m: 0.0  # DBSCAN neighbourhood [m] (0 = 3 × median spacing)
dbscan_core_points: 6  # DBSCAN: neighbours within ε that make a core point
dbscan_min_points: 30  # points of the smallest obstacle cluster (smaller ones are dropped)
smooth_neighbours: 32  # surfaces: each point is moved onto the least-squares plane of this many neighbours before triangulating (scan noise; 0 = off)
surface_method: heightfield  # surfaces: Delaunay triangulation over the best-fit plane (a sheet that is a height field over it, as a blade face or a shell), or ball pivoting (any sheet)
surface_spacing_factor: 2.0  # surfaces: triangulate the smoothed points thinned to this × the scan's spacing (longer edges: less tilt from the noise left along the normal)
max_edge_factor: 3.0  # heightfield: drop triangles with an edge longer than this × the triangulated spacing
bpa_radius_factors: [1.5, 3.0, 6.0]  # ball-pivoting radii of surfaces, × median spacing
poisson_depth: 7  # screened Poisson octree depth of obstacles
poisson_trim_quantile: 0.0  # obstacles: drop Poisson vertices below this density quantile (opens the mesh; 0 = keep it closed)
root: largest  # default root curve of surfaces: largest | {near: [x,y,z]}
no_go: []  # no-go regions: {type: box, min, max} | {type: halfspace, normal, offset}
