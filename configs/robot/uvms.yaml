# robot/uvms: see plugins/robot/uvms.py
plugin: uvms
hull_size_m: [0.711, 0.394, 0.238]
arm_mount_xyz_m: [0.3555, 0.1, -0.06]
arm2_mount_xyz_m: [0.3555, -0.1, -0.06]
arm2_folded_size_m: [0.124, 0.06, 0.1]
l4_m: 0.2
tool_radius_m: 0.05
tool_face_gap_m: 0.01         # the compliant contact face in front of the tool body: τ_p + 5 mm, so the body stays ≥ 5 mm off a flat blade
tool_cover_bulge_m: 0.003     # the tool's spheres reach ≤ 3 mm past its body (= gap − τ_p − 2 mm planning margin)
tool_cover_sphere_radius_m: 0.025  # spheres of the one-sided disk cover (30 of them)
d_safe_m: 0.5
workspace_lower_m: [-2.5, -2.5, -2.5]
workspace_upper_m: [2.5, 2.5, 2.5]
rpy_lower_rad: [-0.7854, -0.7854, -6.283185307179586]
rpy_upper_rad: [0.7854, 0.7854, 6.283185307179586]
arm_lower_rad: [0.0, 0.0, 0.0, 0.0]
arm_upper_rad: [6.3, 3.8, 3.5, 6.2]
vehicle_lin_vel: 0.1
vehicle_lin_acc: 0.05
vehicle_ang_vel: 0.1
vehicle_ang_acc: 0.05
arm_vel: 0.5
arm_acc: 0.5
home_q_rad: [3.1416, 1.5708, 1.5708, 3.1416]
sphere_cell_m: 0.14
