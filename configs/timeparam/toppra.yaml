plugin: toppra
rate_hz: 50.0
limit_scale: 1.0
discretization: interpolation
grid_subdivide: 1
stop_angle_deg: 60.0
metric_weights: []
min_step: 1.0e-09
