# The paper's simulated scene (Sec. IV): a Wageningen B-series propeller (Z = 3, D = 0.8 m)
# and a NACA 0018 rudder 1.3 m × 0.82 m behind it, ≥ 0.2 m away at every rudder angle,
# plus the vessel's no-go regions (the hull side behind the propeller, above the rudder).
# World frame: origin at the hub centre on the shaft axis, x aft (hull → propeller →
# rudder), z up (rudder stock vertical), y = z × x. Units: metres, degrees.
plugin: bseries_rudder
# propeller (tables of scene.md; Z = 3 fixed by the tables)
diameter_m: 0.8             # D (paper)
ear: 0.5                    # expanded area ratio (B3-50, assumed)
pitch_ratio: 0.8            # P/D (assumed)
hub_ratio: 0.18             # hub diameter / D (B-series 0.167–0.2, assumed)
rake_deg: 15.0              # rake of the generator line, aft (assumed)
camber_to_thickness: 0.5    # a=0.8 mean line camber / t_max (0.5 ≈ flat face)
hub_length_m: 0.26          # cylindrical part of the hub, centred on x = 0
hub_cap_length_m: 0.08      # elliptic boss cap aft of the hub
shaft_radius_m: 0.045
shaft_length_m: 0.5         # forward of the hub, into the hull no-go region
blade0_angle_deg: 0.0       # blade 0 straight up (behind it: the rudder)
# mesh resolution: ~1 cm edges on the blades (geodesics at 1–2 cm)
radial_stations: 40
chord_points: 48
hub_segments: 96
# what to clean
blades: [0, 1, 2]
faces: both                 # both | pressure (aft face) | suction (forward back)
# rudder
rudder_angle_deg: 0.0       # within ±30 (paper sweeps 10 angles)
rudder_span_m: 1.3          # paper
rudder_chord_m: 0.82        # paper
rudder_thickness_ratio: 0.18  # NACA 0018
rudder_stock_chord_frac: 0.3  # stock at 30 % chord from the leading edge
rudder_bottom_z_m: -0.55    # bottom edge 0.15 m below the blade tips; top at +0.75
rudder_gap_m: 0.2           # min rudder–propeller distance at every angle (paper)
rudder_points: 64
# no-go regions (the vessel, values assumed)
hull_gap_m: 0.25            # hull side: x < (propeller's forward-most x) − 0.25
above_rudder_m: 0.1         # z > rudder top + 0.1
