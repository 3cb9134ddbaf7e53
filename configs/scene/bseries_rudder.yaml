# scene/bseries_rudder: Wageningen B3 propeller + NACA 0018 rudder + the vessel's no-go regions (paper, Sec. IV).
# The paper's simulated scene (Sec. IV): a Wageningen B-series propeller (Z = 3, D = 0.8 m)
# and a NACA 0018 rudder 1.3 m × 0.82 m behind it, ≥ 0.2 m away at every rudder angle, plus
# the vessel's no-go regions (the hull side behind the propeller, above the rudder).
# World frame: origin at the hub centre on the shaft axis, x aft (hull → propeller → rudder),
# z up (rudder stock vertical), y = z × x. Units: metres, degrees. Facts and sources:
# /work/shared/spec/scene.md; values marked (assumed) are ours. The mesh resolution (~1 cm
# edges on the blades) decides the geodesics' resolution (1–2 cm).
# generated from propcover.plugins.scene.generated.BSeriesRudderParams by `make configs`: edit the dataclass, not this file
plugin: bseries_rudder
diameter_m: 0.8  # propeller diameter D [m] (paper: 0.8)
scale_lengths: false  # every length below except D is given for the paper's D = 0.8 m and scaled by D / 0.8 (a geometrically similar scene: hub, shaft, rudder, gaps, no-go offsets); mesh stations are not scaled
n_blades: 3  # number of blades Z (paper: 3; the B-series tables cover 3 … 7)
ear: 0.5  # expanded area ratio A_E/A_0 (B3-50: 0.5, assumed)
pitch_ratio: 0.8  # pitch over diameter P/D (constant face pitch; assumed)
hub_ratio: 0.18  # hub diameter over D (B-series: 0.167–0.2; assumed)
rake_deg: 15.0  # rake of the generator line, aft positive [deg] (assumed)
camber_to_thickness: 0.5  # max camber of the a=0.8 mean line over t_max (0.5 ≈ flat face)
hub_length_m: 0.26  # length of the hub's cylindrical part [m]
hub_cap_length_m: 0.08  # length of the elliptic boss cap aft of the hub [m]
shaft_radius_m: 0.045  # shaft radius [m] (below the hub radius)
shaft_length_m: 0.5  # shaft length forward of the hub [m]
blade0_angle_deg: 0.0  # angle of blade 0 from +z toward +y [deg]
radial_stations: 40  # rings from the hub to the tip (plus the tip point)
chord_points: 48  # chord stations per side of each section
hub_segments: 96  # segments around the hub and shaft
blades: [0, 1, 2]  # blades to clean, out of 0 … n_blades − 1
faces: both  # blade faces to clean: both, pressure (aft face) or suction (forward back)
rudder_angle_deg: 0.0  # rudder angle about its stock, +z positive [deg], within ±30
rudder_span_m: 1.3  # rudder span (height) [m] (paper: 1.3)
rudder_chord_m: 0.82  # rudder chord [m] (paper: 0.82)
rudder_thickness_ratio: 0.18  # NACA 00xx thickness over chord (0018)
rudder_stock_chord_frac: 0.3  # stock axis position from the LE over chord
rudder_bottom_z_m: -0.55  # z of the rudder's bottom edge [m]
rudder_gap_m: 0.2  # min rudder–propeller distance at every angle [m] (paper: 0.2)
rudder_points: 64  # points per side of the rudder section
hull_gap_m: 0.25  # hull-side no-go starts this far forward of the propeller [m]
above_rudder_m: 0.1  # no-go above this height over the rudder's top edge [m]
