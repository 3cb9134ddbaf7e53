# robot/uvms: The paper's UVMS (VideoRay Defender + Reach Alpha 5 + cleaning disk) as a RobotSpec.
# The base class of the class hierarchy.
#
# When called, it accepts no arguments and returns a new featureless
# instance that has no instance attributes and cannot be given any.
# generated from propcover.plugins.robot.uvms.UVMSParams by `make configs`: edit the dataclass, not this file
plugin: uvms
hull_size_m: [0.711, 0.394, 0.238]  # VideoRay Defender hull box (x, y, z) [m]
arm_mount_xyz_m: [0.3555, 0.1, -0.06]  # arm base on the hull front face, in F_v [m]
arm2_mount_xyz_m: [0.3555, -0.1, -0.06]  # second (folded) arm's base, in F_v [m]
arm2_folded_size_m: [0.124, 0.06, 0.1]  # box of the folded second arm ahead of its base [m]
l4_m: 0.2  # elbow joint to cleaning surface along the forearm, incl. tool [m]
tool_radius_m: 0.05  # r_t: radius of the cleaning disk [m]
tool_face_gap_m: 0.01  # the tool's collision body starts this far behind the contact plane: the compliant contact face in front of it is not part of the body [m]
tool_cover_bulge_m: 0.003  # the tool's collision spheres reach at most this far beyond its body toward the contact plane (< tool_face_gap_m) [m]
tool_cover_sphere_radius_m: 0.025  # radius of the spheres covering the tool disk (larger: fewer spheres that bulge more behind and beside the disk) [m]
d_safe_m: 0.5  # vehicle-arm clearance of eq. (2e) [m]
workspace_lower_m: [-2.5, -2.5, -2.5]  # vehicle position lower bound η_p [m]
workspace_upper_m: [2.5, 2.5, 2.5]  # vehicle position upper bound η_p [m]
workspace_padding_m: null  # if set, the vehicle position bounds are the surfaces' bounding box padded by this on every side [m] (scenes of any size); null = workspace_lower_m / workspace_upper_m
rpy_lower_rad: [-0.7854, -0.7854, -6.283185307179586]  # vehicle roll, pitch, yaw lower bounds (assumed) [rad]
rpy_upper_rad: [0.7854, 0.7854, 6.283185307179586]  # vehicle roll, pitch, yaw upper bounds (assumed) [rad]
arm_lower_rad: [0.0, 0.0, 0.0, 0.0]  # axis_e, d, c, b lower limits (bpl xacro) [rad]
arm_upper_rad: [6.3, 3.8, 3.5, 6.2]  # axis_e, d, c, b upper limits (bpl xacro) [rad]
vehicle_lin_vel: 0.1  # vehicle linear velocity limit [m/s] (assumed)
vehicle_lin_acc: 0.05  # vehicle linear acceleration limit [m/s²] (assumed)
vehicle_ang_vel: 0.1  # vehicle roll/pitch/yaw rate limit [rad/s] (assumed)
vehicle_ang_acc: 0.05  # vehicle angular acceleration limit [rad/s²] (assumed)
arm_vel: 0.5  # arm joint velocity limit [rad/s] (manufacturer)
arm_acc: 0.5  # arm joint acceleration limit [rad/s²] (assumed)
vehicle_lin_jerk: 0.5  # vehicle linear jerk limit [m/s³] (assumed: 10 × vehicle_lin_acc per s, full thrust change in 0.1 s)
vehicle_ang_jerk: 0.5  # vehicle roll/pitch/yaw jerk limit [rad/s³] (assumed: 10 × vehicle_ang_acc per s)
arm_jerk: 5.0  # arm joint jerk limit [rad/s³] (assumed: 10 × arm_acc per s)
home_q_rad: [3.1416, 1.5708, 1.5708, 3.1416]  # arm home configuration [rad]
sphere_cell_m: 0.14  # max cell edge of the sphere cover of boxes [m]
self_collision: true  # the planner also keeps non-adjacent links apart (sphere pairs; the Alpha 5's limits and (2e) alone do not: m2_link reached 1.6 mm into m1_link; the verifier checks the URDF bodies exactly either way)
