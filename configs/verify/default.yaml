plugin: default
rate_hz: 20.0
rel_tol: 0.005
pos_tol: 1.0e-06
tau_p_m: ${paper.tau_p_m}
tau_o: ${paper.tau_o}
crease_angle_deg: 60.0
edge_tol_m: 0.0002
d_min_m: 0.0
fcl_band_m: 0.02
fcl_min_samples: 256
fcl_max_pairs: 200000
check_uniform: true
playback_rate_hz: 5.0
sharp_turn_deg: 30.0
min_turn_step_m: 0.001
chunk: 4096
coverage_samples: 20000   # area-uniform blade points for area_coverage (0 = skip)
coverage_depth_m: 0.01    # a point is under the disk when within this of the disk plane [m]
coverage_seed: 0
