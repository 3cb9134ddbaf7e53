# robot/urdf: A robot from the user's URDF file (fixed or floating base).
# Any robot from its URDF: frames, limits, collision spheres, self-collision pairs.
# generated from propcover.plugins.robot.user_urdf.URDFParams by `make configs`: edit the dataclass, not this file
plugin: urdf
urdf_path: ''  # path of the robot's URDF file
tool_frame: tool_link  # URDF link/frame of the tool frame F_t
vehicle_frame: base_link  # URDF link/frame of the vehicle frame F_v
floating_base: true  # the root link is a free-floating vehicle (6 extra DOF)
base_lower: [-2.5, -2.5, -2.5, -0.7854, -0.7854, -6.283185307179586]  # floating base x, y, z [m], roll, pitch, yaw [rad] lower bounds
base_upper: [2.5, 2.5, 2.5, 0.7854, 0.7854, 6.283185307179586]  # floating base upper bounds
workspace_padding_m: null  # floating base: if set, its x, y, z bounds are the surfaces' bounding box padded by this on every side [m]; null = base_lower / base_upper
base_vel: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # floating base velocity limits [m/s, rad/s]
base_acc: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]  # floating base acceleration limits [m/s², rad/s²]
joint_lower: []  # joint lower limits overriding the URDF (empty: from the URDF)
joint_upper: []  # joint upper limits overriding the URDF (empty: from the URDF)
joint_vel: []  # joint velocity limits overriding the URDF (empty: from the URDF)
joint_acc: 0.5  # joint acceleration limit, all joints [rad/s² | m/s²]
base_jerk: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]  # floating base jerk limits [m/s³, rad/s³] (10 × base_acc per s)
joint_jerk: 5.0  # joint jerk limit, all joints [rad/s³ | m/s³] (10 × joint_acc per s)
continuous_range_rad: 6.283185307179586  # continuous joints without override are limited to ± this
home: []  # home ξ (empty: base at zero, joints mid-range)
sphere_cell_m: 0.14  # with cover_tolerance_m = 0: max cell edge of the sphere cover of boxes/meshes [m] (a box's spheres reach up to 0.87 × this past its faces)
cover_tolerance_m: 0.02  # the spheres covering a cylinder, box or mesh box reach at most this far beyond it [m] (smaller: more spheres; 0 = one sphere per cylinder slab, up to the radius past each end cap, and per sphere_cell_m box cell)
exclude_links: []  # links whose collision geometry is not in P_R
extra_spheres: []  # more spheres: [{frame, center: [x,y,z], radius}] [m]
tool_cover_bulge_m: 0.003  # the tool link's spheres reach at most this far beyond its collision geometry toward the contact plane (tool x) [m]
tool_cover_sphere_radius_m: 0.025  # largest sphere of the tool link's one-sided cover [m]
tool_radius_m: 0.05  # r_t: radius of the cleaning disk [m]
d_safe_m: 0.5  # vehicle-arm clearance of eq. (2e) [m] (floating base only)
self_collision: true  # the planner keeps non-adjacent links apart (sphere pairs); the verifier checks the URDF bodies exactly either way
srdf_path: ''  # an SRDF whose <disable_collisions> pairs may touch (empty: none)
self_collision_disabled: []  # more link pairs that may touch: [[link_a, link_b], ...]
