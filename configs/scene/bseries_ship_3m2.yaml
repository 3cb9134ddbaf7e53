# Preset of scene/bseries_rudder: the ship propeller's design (Z = 5, EAR 0.6, P/D 1.0) at D = 3.2 m, for the growth curve of issue #23 (~10 m² of blade faces).
# The rest of the scene is the paper's, scaled with D (scale_lengths: the rudder 1.3 × 0.82 m
# and its 0.2 m gap, the hub, shaft and no-go offsets are × D / 0.8 m); the mesh stations give
# ~2 cm edges on the blades (the paper's scene: ~1 cm). Give the vehicle a box that holds the
# scene with robot.workspace_padding_m (e.g. 1.5: the blades' box ± 1.5 m).
defaults:
  - bseries_rudder
  - _self_
diameter_m: 3.2
n_blades: 5
ear: 0.6
pitch_ratio: 1.0
scale_lengths: true
blades: [0, 1, 2, 3, 4]
radial_stations: 64
chord_points: 52
