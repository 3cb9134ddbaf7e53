# simulate/mujoco: Closed-loop execution of the trajectory in MuJoCo: hydrodynamics, thrusters, arm motors, tool contact.
# simulate/mujoco: closed-loop execution of the trajectory in MuJoCo (docs/stages/simulate.md).
# generated from propcover.plugins.simulate.mujoco_sim.MujocoParams by `make configs`: edit the dataclass, not this file
plugin: mujoco
controller: computed_torque  # computed_torque = M(q)(q̈_ref + PID) + c − passive (not the water's forces): the trajectory's accelerations fed forward through MuJoCo's rigid-body dynamics (default: the decoupled pid loses the default scene's plan at a touch-down, docs/stages/simulate.md); pid = the paper's PID on ξ
duration_s: 0.0  # simulate the first this many seconds of the trajectory; 0 = all of it
timestep_s: 0.002  # physics and control step [s]
rate_hz: 50.0  # rate of the recorded states (simulation.json, the bag, rerun) [Hz]
current_m_s: [0.0, 0.0, 0.0]  # constant water current (x, y, z) in the world [m/s]
fluid_model: inertia  # MuJoCo fluid forces: inertia = each body's equivalent-inertia box (drag); ellipsoid = per geom (drag, added mass, lift)
buoyancy_ratio: 1.0  # buoyancy / weight of every robot body (1 = neutral)
link_masses_kg: {base_link: 9.0, arm2_home: 0.8, alpha_base_link: 0.34, m2_1_1_link: 0.19, m2_link: 0.14, m2_1_3_link: 0.19, m1_link: 0.18, tool_link: 0.5}  # mass of URDF links [kg], spread over each link's collision geoms by volume; {} = the URDF's <inertial> (or its geoms at water density)
thrust_max_n: [60.0, 60.0, 60.0]  # thruster force limit along the vehicle's x, y, z [N]
torque_max_nm: [20.0, 20.0, 20.0]  # thruster torque limit about the vehicle's x, y, z [N·m] (assumed; at 10 the default scene saturates 31 % of the time)
joint_effort_default_nm: 9.0  # arm motor torque limit where the URDF states no effort [N·m]
joint_armature_kgm2: 0.01  # reflected inertia of each arm motor [kg·m²]
joint_damping_nms: 0.05  # viscous friction of each arm joint [N·m·s/rad]
vehicle_bandwidth_hz: 2.0  # controller bandwidth of the vehicle's six DOFs [Hz]
arm_bandwidth_hz: 5.0  # controller bandwidth of the arm joints [Hz]
damping_ratio: 1.0  # controller damping ratio ζ
integral_ratio: 0.1  # integral gain K_i = K_p · ω · this
integral_limit: 0.3  # the integral term stays within this share of the actuator's limit (anti-windup)
contact_force_n: 5.0  # normal force commanded along the tool axis on contact segments [N]
tool_face_gap_m: 0.01  # depth of the compliant cleaning face in front of the tool's rigid body (robot/uvms tool_face_gap_m) [m]
face_stiffness_n_m: 2000.0  # contact stiffness of the cleaning face [N/m]
face_damping_ns_m: 40.0  # contact damping of the cleaning face [N·s/m]
face_friction: 0.3  # sliding friction of the face on the blade (and of every contact)
scene_cell_m: 0.03  # the scene's meshes are collided as the convex hulls of their parts in cubes of this edge [m]
coverage_depth_m: 0.01  # area swept: a surface point is under the disk when within this of its plane (the verifier's coverage_depth_m) [m]
coverage_samples: 20000  # area-uniform surface points of the swept-area estimate (the verifier's coverage_samples)
