plugin: default
rate_hz: 20.0
rel_tol: 0.005
pos_tol: 1.0e-06
tau_p_m: ${paper.tau_p_m}
tau_o: ${paper.tau_o}
crease_angle_deg: 60.0
edge_tol_m: 0.0002
d_min_m: 0.0              # every exported collision body keeps > this from every mesh [m]
tool_margin_m: 0.001      # the tool body behind its contact face keeps ≥ this from every mesh [m]
exact_max_step_m: 0.002   # exact check: tool/base steps between checked configurations [m]
exact_max_joint_step_rad: 0.005
exact_band_m: 0.05        # body–mesh pairs within this (bounding-sphere bound) are measured exactly [m]
check_uniform: true
playback_rate_hz: 5.0
sharp_turn_deg: 30.0
min_turn_step_m: 0.001
chunk: 4096
coverage_samples: 20000   # area-uniform blade points for area_coverage (0 = skip)
coverage_depth_m: 0.01    # a point is under the disk when within this of the disk plane [m]
coverage_seed: 0
