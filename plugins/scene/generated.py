"""Stage ``scene/bseries_rudder``: the paper's simulated scene, generated from parameters.

World frame (metres): the propeller frame of ``bseries.py``.
    origin  centre of the hub's cylindrical part, on the shaft axis
    x       shaft axis, pointing aft: hull (−x) → propeller → rudder (+x)
    z       up; the rudder stock is vertical;  y = z × x
Objects
    propeller   Z = n_blades (3 in the paper) right-handed B-series blades (blade 0 up by default), hub ±hub_length/2
                with an elliptic boss cap aft, the shaft running forward into the hull
    rudder      NACA 00xx, span along z from ``rudder_bottom_z_m``, leading edge toward the
                propeller, stock vertical through (x_stock, 0) at ``rudder_stock_chord_frac``
                of the chord; positive ``rudder_angle_deg`` turns it about +z (trailing edge
                toward +y). x_stock is set so that *for every angle in ±30°* the rudder lies
                at least ``rudder_gap_m`` aft of the propeller's aft-most point (a separating
                plane x = const), so the mesh distance is ≥ rudder_gap_m at every angle and
                x_stock does not depend on the current angle.
    no-go       "hull_behind_propeller": x < x_fwd − hull_gap_m (x_fwd: the propeller's
                forward-most point without the shaft) — the hull side, no access;
                "above_rudder": z > rudder top + above_rudder_m (the hull above the rudder).
The UVMS works in the free water aft of the hull boundary and below the hull: beside the
propeller (|y| ≳ R) and aft of it next to the rudder, where the blades' pressure faces
(facing +x) and, reaching around, their suction backs are in reach of the arm.

Surfaces: one mesh per selected blade (``blades``), both faces by default (``faces``),
outward normals, ``root_vertices`` = the ring on the hub cylinder. Obstacles: every blade
as a watertight solid ("prop_blade_k"), "hub" (hub + boss cap + shaft, one solid of
revolution) and "rudder". The surfaces depend on the propeller params only, so changing
``rudder_angle_deg`` leaves the ``surfaces`` artifact (and its cache entry) unchanged.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage, StageContext
from propcover.plugins.scene import bseries as bs
from propcover.plugins.scene import validate as val
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.scene.viz import export_scene, log_scene


PAPER_DIAMETER_M = 0.8  # the paper's propeller; the length params are its scene's
SCALED_LENGTHS = ("hub_length_m", "hub_cap_length_m", "shaft_radius_m", "shaft_length_m", "rudder_span_m",
                  "rudder_chord_m", "rudder_bottom_z_m", "rudder_gap_m", "hull_gap_m", "above_rudder_m")


@dataclass
class BSeriesRudderParams:
    """The paper's simulated scene (Sec. IV): a Wageningen B-series propeller (Z = 3, D = 0.8 m)
    and a NACA 0018 rudder 1.3 m × 0.82 m behind it, ≥ 0.2 m away at every rudder angle, plus
    the vessel's no-go regions (the hull side behind the propeller, above the rudder).
    World frame: origin at the hub centre on the shaft axis, x aft (hull → propeller → rudder),
    z up (rudder stock vertical), y = z × x. Units: metres, degrees. Facts and sources:
    /work/shared/spec/scene.md; values marked (assumed) are ours. The mesh resolution (~1 cm
    edges on the blades) decides the geodesics' resolution (1–2 cm)."""

    # propeller (B-series, Z = 3 in the paper)
    diameter_m: float = param(0.8, gt=0.0, help="propeller diameter D [m] (paper: 0.8)")
    scale_lengths: bool = param(False, help="every length below except D is given for the paper's D = 0.8 m "
                                            "and scaled by D / 0.8 (a geometrically similar scene: hub, shaft, "
                                            "rudder, gaps, no-go offsets); mesh stations are not scaled")
    n_blades: int = param(3, ge=3, le=7, help="number of blades Z (paper: 3; the B-series tables cover 3 … 7)")
    ear: float = param(0.5, ge=0.3, le=1.05, help="expanded area ratio A_E/A_0 (B3-50: 0.5, assumed)")
    pitch_ratio: float = param(0.8, ge=0.5, le=1.4, help="pitch over diameter P/D (constant face pitch; assumed)")
    hub_ratio: float = param(0.18, ge=0.1, le=0.35, help="hub diameter over D (B-series: 0.167–0.2; assumed)")
    rake_deg: float = param(15.0, ge=-20.0, le=25.0, help="rake of the generator line, aft positive [deg] (assumed)")
    camber_to_thickness: float = param(0.5, ge=0.0, le=1.0,
                                       help="max camber of the a=0.8 mean line over t_max (0.5 ≈ flat face)")
    hub_length_m: float = param(0.26, gt=0.0, help="length of the hub's cylindrical part [m]")
    hub_cap_length_m: float = param(0.08, ge=0.0, help="length of the elliptic boss cap aft of the hub [m]")
    shaft_radius_m: float = param(0.045, gt=0.0, help="shaft radius [m] (below the hub radius)")
    shaft_length_m: float = param(0.5, gt=0.0, help="shaft length forward of the hub [m]")
    blade0_angle_deg: float = param(0.0, help="angle of blade 0 from +z toward +y [deg]")
    # mesh resolution (decides the geodesic resolution on the surfaces)
    radial_stations: int = param(40, ge=4, help="rings from the hub to the tip (plus the tip point)")
    chord_points: int = param(48, ge=8, help="chord stations per side of each section")
    hub_segments: int = param(96, ge=12, help="segments around the hub and shaft")
    # what to clean
    blades: list[int] = param([0, 1, 2], help="blades to clean, out of 0 … n_blades − 1")
    faces: str = param("both", choices=("both", "pressure", "suction"),
                       help="blade faces to clean: both, pressure (aft face) or suction (forward back)")
    # rudder
    rudder_angle_deg: float = param(0.0, ge=-bs.RUDDER_ANGLE_LIMIT_DEG, le=bs.RUDDER_ANGLE_LIMIT_DEG,
                                    help="rudder angle about its stock, +z positive [deg], within ±30")
    rudder_span_m: float = param(1.3, gt=0.0, help="rudder span (height) [m] (paper: 1.3)")
    rudder_chord_m: float = param(0.82, gt=0.0, help="rudder chord [m] (paper: 0.82)")
    rudder_thickness_ratio: float = param(0.18, gt=0.0, le=0.4, help="NACA 00xx thickness over chord (0018)")
    rudder_stock_chord_frac: float = param(0.3, ge=0.0, le=1.0, help="stock axis position from the LE over chord")
    rudder_bottom_z_m: float = param(-0.55, help="z of the rudder's bottom edge [m]")
    rudder_gap_m: float = param(0.2, ge=0.0, help="min rudder–propeller distance at every angle [m] (paper: 0.2)")
    rudder_points: int = param(64, ge=8, help="points per side of the rudder section")
    # no-go regions (the vessel, not modelled as a mesh)
    hull_gap_m: float = param(0.25, ge=0.0, help="hull-side no-go starts this far forward of the propeller [m]")
    above_rudder_m: float = param(0.1, ge=0.0, help="no-go above this height over the rudder's top edge [m]")

    def effective(self) -> "BSeriesRudderParams":
        """These params with ``scale_lengths`` applied: the lengths the scene is built from."""
        if not self.scale_lengths:
            return self
        f = self.diameter_m / PAPER_DIAMETER_M
        return dataclasses.replace(self, scale_lengths=False, **{k: getattr(self, k) * f for k in SCALED_LENGTHS})

    def validate(self, where: str) -> None:
        eff = self.effective()
        bad = [b for b in self.blades if b not in range(self.n_blades)]
        if bad or len(set(self.blades)) != len(self.blades) or not self.blades:
            raise ConfigError(f"{where}.blades = {self.blades!r}: give distinct blade numbers out of "
                              f"{list(range(self.n_blades))} (n_blades = {self.n_blades}), at least one")
        if eff.shaft_radius_m >= self.hub_ratio * self.diameter_m / 2:
            scaled = f" (× D/{PAPER_DIAMETER_M} = {eff.shaft_radius_m:.4f} m)" if self.scale_lengths else ""
            raise ConfigError(f"{where}.shaft_radius_m = {self.shaft_radius_m}{scaled} must be below the hub radius "
                              f"{self.hub_ratio * self.diameter_m / 2:.4f} m (hub_ratio·D/2)")

    def design(self) -> bs.PropellerDesign:
        return bs.PropellerDesign(
            diameter_m=self.diameter_m, n_blades=self.n_blades, ear=self.ear, pitch_ratio=self.pitch_ratio, hub_ratio=self.hub_ratio,
            rake_rad=float(np.deg2rad(self.rake_deg)), camber_to_thickness=self.camber_to_thickness,
            hub_length_m=self.hub_length_m, hub_cap_length_m=self.hub_cap_length_m,
            shaft_radius_m=self.shaft_radius_m, shaft_length_m=self.shaft_length_m,
            blade0_angle_rad=float(np.deg2rad(self.blade0_angle_deg)), radial_stations=self.radial_stations,
            chord_points=self.chord_points, hub_segments=self.hub_segments)


def build_propeller(des: bs.PropellerDesign) -> tuple[list[bs.BladeMesh], tuple[np.ndarray, np.ndarray]]:
    """All blades (watertight solids) and the hub + shaft."""
    bs.check_design(des)
    return [bs.build_blade(des, k) for k in range(des.n_blades)], bs.build_hub(des)


def build_rudder(p: BSeriesRudderParams, propeller_verts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """The rudder mesh at ``p.rudder_angle_deg`` and where it sits (x_stock, z range).

    ``propeller_verts`` are the propeller's meshes (without the shaft, which ends forward)
    in the world frame; the stock position is independent of the current angle.
    """
    sec = bs.naca00_section(p.rudder_chord_m, p.rudder_thickness_ratio, p.rudder_points)
    stock = p.rudder_stock_chord_frac * p.rudder_chord_m
    rel = sec - np.array([stock, 0.0])  # section relative to the stock axis
    x_aft = max(float(v[:, 0].max()) for v in propeller_verts)
    lead = bs.min_x_over_angles(rel, np.deg2rad(bs.RUDDER_ANGLE_LIMIT_DEG))
    x_stock = x_aft + p.rudder_gap_m - lead
    z0 = p.rudder_bottom_z_m
    z1 = z0 + p.rudder_span_m
    V, F = bs.extrude_section(rel + np.array([x_stock, 0.0]), z0, z1, n_span=max(2, int(np.ceil(p.rudder_span_m / 0.1)) + 1))
    V = bs.rotate_z(V, float(np.deg2rad(p.rudder_angle_deg)), (x_stock, 0.0))
    return V, F, {"x_stock": x_stock, "z_bottom": z0, "z_top": z1}


def no_go_regions(p: BSeriesRudderParams, x_fwd: float, z_top: float) -> list[dict[str, Any]]:
    """The vessel constraints of the paper as half-spaces (forbidden where normal·p > offset)."""
    x_hull = x_fwd - p.hull_gap_m
    return [
        {"name": "hull_behind_propeller", "type": "halfspace", "normal": [-1.0, 0.0, 0.0], "offset": -x_hull},
        {"name": "above_rudder", "type": "halfspace", "normal": [0.0, 0.0, 1.0], "offset": z_top + p.above_rudder_m},
    ]


def generate(p: BSeriesRudderParams) -> tuple[SurfaceSet, ObstacleSet, dict[str, float], list[str]]:
    """The whole scene: (surfaces, obstacles, placement facts, warnings of the shared checks)."""
    p = p.effective()
    des = p.design()
    blades, (hub_v, hub_f) = build_propeller(des)
    names, verts, faces, roots = [], [], [], []
    for k in p.blades:
        V, F, R = bs.blade_surface(blades[k], p.faces)
        names.append(f"blade_{k}" if p.faces == "both" else f"blade_{k}_{p.faces}")
        verts.append(V)
        faces.append(F)
        roots.append(R.astype(np.int64))
    surfaces = SurfaceSet(names=names, vertices=verts, faces=faces, root_vertices=roots)
    # the propeller without the shaft decides the rudder and hull placement
    half = 0.5 * des.hub_length_m
    hub_only = hub_v[hub_v[:, 0] >= -half - 1e-12]
    prop = [b.vertices for b in blades] + [hub_only]
    rud_v, rud_f, where = build_rudder(p, prop)
    x_fwd = min(float(v[:, 0].min()) for v in prop)
    obstacles = ObstacleSet(
        names=[f"prop_blade_{k}" for k in range(des.n_blades)] + ["hub", "rudder"],
        vertices=[b.vertices for b in blades] + [hub_v, rud_v],
        faces=[b.faces for b in blades] + [hub_f, rud_f],
        no_go=no_go_regions(p, x_fwd, where["z_top"]),
    )
    where.update({"x_fwd": x_fwd, "x_aft": max(float(v[:, 0].max()) for v in prop)})
    # the same checks as for user files (they guard the generator against odd params)
    warnings: list[str] = []
    for name, V, F in zip(surfaces.names, surfaces.vertices, surfaces.faces):
        warnings += val.check_surface(V, F, f"generated surface {name!r}")
    for name, V, F in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        warnings += val.check_obstacle(V, F, f"generated obstacle {name!r}")[1]
    return surfaces, obstacles, where, warnings


@register
class BSeriesRudderScene(Stage):
    """Wageningen B3 propeller + NACA 0018 rudder + the vessel's no-go regions (paper, Sec. IV)."""

    family = "scene"
    name = "bseries_rudder"
    version = "1"
    Params = BSeriesRudderParams
    inputs: dict[str, type] = {}
    outputs = {"surfaces": SurfaceSet, "obstacles": ObstacleSet}
    description = "generated B-series propeller (Z = 3 … 7) and rudder; blades to clean, obstacles, no-go regions"

    def run(self, inputs: dict[str, Any], ctx: StageContext) -> dict[str, Any]:
        surfaces, obstacles, where, warnings = generate(self.params)
        for w in warnings:
            ctx.note(f"warning: {w}")
        nv = sum(len(v) for v in surfaces.vertices)
        ctx.note(f"{len(surfaces.names)} surface(s), {nv} vertices; rudder stock at x = {where['x_stock']:.3f} m, "
                 f"z ∈ [{where['z_bottom']:.2f}, {where['z_top']:.2f}] m, angle {self.params.rudder_angle_deg:+.1f}°")
        return {"surfaces": surfaces, "obstacles": obstacles}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        log_scene(outputs["surfaces"], outputs["obstacles"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        return export_scene(outputs["surfaces"], outputs["obstacles"], folder)
