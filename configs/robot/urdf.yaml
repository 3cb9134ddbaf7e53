# robot/urdf: see plugins/robot/user_urdf.py
plugin: urdf
urdf_path: ''
tool_frame: tool_link
vehicle_frame: base_link
floating_base: true
base_lower: [-2.5, -2.5, -2.5, -0.7854, -0.7854, -6.283185307179586]
base_upper: [2.5, 2.5, 2.5, 0.7854, 0.7854, 6.283185307179586]
base_vel: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
base_acc: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
joint_lower: []
joint_upper: []
joint_vel: []
joint_acc: 0.5
continuous_range_rad: 6.283185307179586
home: []
sphere_cell_m: 0.14
exclude_links: []
extra_spheres: []
tool_cover_bulge_m: 0.003      # the tool link's spheres reach at most this far past its body toward the contact plane [m]
tool_cover_sphere_radius_m: 0.025
tool_radius_m: 0.05
d_safe_m: 0.5
