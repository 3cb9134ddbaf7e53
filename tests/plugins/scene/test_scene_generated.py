"""scene/bseries_rudder: the generated B-series propeller + rudder, measured from its meshes."""
from __future__ import annotations

import json

import fcl
import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from propcover.core.artifacts import content_digest
from propcover.core.errors import ConfigError
from propcover.core.params import build_params
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.scene import bseries as bs
from propcover.plugins.scene import validate as val
from propcover.plugins.scene.generated import BSeriesRudderParams, BSeriesRudderScene, generate

D = 0.8
EAR = 0.5
SMALL = {"radial_stations": 12, "chord_points": 12, "hub_segments": 24, "rudder_points": 12}


class TestBSeriesRudderContract(StageContract):
    stage_cls = BSeriesRudderScene
    params = {"rudder_angle_deg": 10.0}

    def make_inputs(self):
        return {}


@pytest.fixture(scope="module")
def scene():
    out = run_stage(BSeriesRudderScene, {}, {})
    return out["surfaces"], out["obstacles"]


def obstacle(obstacles, name):
    i = obstacles.names.index(name)
    return obstacles.vertices[i], obstacles.faces[i]


def propeller_parts(obstacles):
    return [(n, V, F) for n, V, F in zip(obstacles.names, obstacles.vertices, obstacles.faces) if n != "rudder"]


def test_three_blades_at_120_degrees(scene):
    surfaces, obstacles = scene
    blades = [n for n in obstacles.names if n.startswith("prop_blade_")]
    assert len(blades) == 3 and surfaces.names == ["blade_0", "blade_1", "blade_2"]
    angles = []
    for name in blades:
        V, _ = obstacle(obstacles, name)
        tip = V[np.argmax(np.hypot(V[:, 1], V[:, 2]))]
        angles.append(np.degrees(np.arctan2(tip[1], tip[2])) % 360.0)
    gaps = np.diff(sorted(angles) + [sorted(angles)[0] + 360.0])
    assert np.allclose(gaps, 120.0, atol=0.5), angles


def test_diameter_within_one_percent(scene):
    _, obstacles = scene
    V = np.concatenate([obstacle(obstacles, n)[0] for n in obstacles.names if n.startswith("prop_blade_")])
    diameter = 2.0 * np.hypot(V[:, 1], V[:, 2]).max()
    assert abs(diameter - D) <= 0.01 * D, diameter


def test_obstacles_watertight_and_outward(scene):
    _, obstacles = scene
    for name, V, F in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        m = trimesh.Trimesh(V, F, process=False)
        assert m.is_watertight, name
        assert m.is_winding_consistent, name
        assert m.volume > 0, name  # outward normals


def section_at(V, F, r):
    """Cut a blade (pointing up, +z) with the cylinder of radius r; return unwrapped (s, x) segments."""
    rho = np.hypot(V[:, 1], V[:, 2])
    s = r * np.arctan2(V[:, 1], V[:, 2])
    cyl = trimesh.Trimesh(np.column_stack([rho, s, V[:, 0]]), F, process=False)
    seg = trimesh.intersections.mesh_plane(cyl, plane_normal=[1.0, 0.0, 0.0], plane_origin=[r + 1e-9, 0.0, 0.0])
    return seg[:, :, 1:]  # (K, 2, 2): (s, x) end points


def chord_and_thickness(seg):
    """Chord = the section's longest extent; thickness = max extent normal to that chord line."""
    pts = seg.reshape(-1, 2)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    i, j = np.unravel_index(np.argmax(d), d.shape)
    chord = d[i, j]
    e = (pts[j] - pts[i]) / chord
    nrm = np.array([-e[1], e[0]])
    u = (seg - pts[i]) @ e  # (K, 2)
    v = (seg - pts[i]) @ nrm
    best = 0.0
    for uu in np.linspace(0.02, 0.98, 400) * chord:
        cross = (u[:, 0] - uu) * (u[:, 1] - uu) <= 0
        cross &= u[:, 0] != u[:, 1]
        if cross.sum() < 2:
            continue
        w = (uu - u[cross, 0]) / (u[cross, 1] - u[cross, 0])
        vv = v[cross, 0] + w * (v[cross, 1] - v[cross, 0])
        best = max(best, vv.max() - vv.min())
    return chord, best


def test_chord_and_thickness_at_half_radius_match_tables(scene):
    _, obstacles = scene
    V, F = obstacle(obstacles, "prop_blade_0")  # blade 0 points up (+z) by default
    chord, thick = chord_and_thickness(section_at(V, F, 0.5 * D / 2))
    chord_table = 2.120 * D * EAR / 3  # K·D·EAR/Z at r/R = 0.5
    thick_table = (0.0340 - 3 * 0.0025) * D  # (A_r − Z·B_r)·D
    assert abs(chord - chord_table) <= 0.02 * chord_table, (chord, chord_table)
    assert abs(thick - thick_table) <= 0.02 * thick_table, (thick, thick_table)


def mesh_distance(Va, Fa, Vb, Fb):
    def obj(V, F):
        m = fcl.BVHModel()
        m.beginModel(len(V), len(F))
        m.addSubModel(V.astype(np.float64), F.astype(np.int32))
        m.endModel()
        return fcl.CollisionObject(m, fcl.Transform())

    return fcl.distance(obj(Va, Fa), obj(Vb, Fb), fcl.DistanceRequest(), fcl.DistanceResult())


@pytest.mark.parametrize("angle", [-30.0, 0.0, 30.0])
def test_rudder_propeller_distance_at_least_gap(angle):
    out = run_stage(BSeriesRudderScene, {**SMALL, "rudder_angle_deg": angle}, {})
    obstacles = out["obstacles"]
    Vr, Fr = obstacle(obstacles, "rudder")
    dists = [mesh_distance(V, F, Vr, Fr) for _, V, F in propeller_parts(obstacles)]
    d = min(dists)
    # an upper bound from vertex pairs: fcl cannot be trivially wrong (e.g. 0 or huge)
    vv = min(cKDTree(V).query(Vr)[0].min() for _, V, _ in propeller_parts(obstacles))
    assert d <= vv + 1e-9
    assert d >= 0.2 - 1e-6, (angle, d)
    assert d <= 0.3, (angle, d)  # placed close, as on a ship, not far away


def test_rudder_angle_leaves_surfaces_unchanged():
    digests = {}
    for angle in (-30.0, 0.0, 30.0):
        out = run_stage(BSeriesRudderScene, {**SMALL, "rudder_angle_deg": angle}, {})
        digests[angle] = (content_digest(out["surfaces"]), content_digest(out["obstacles"]))
    assert len({s for s, _ in digests.values()}) == 1
    assert len({o for _, o in digests.values()}) == 3


def test_rudder_angle_range_checked():
    for bad in (-30.5, 31.0):
        with pytest.raises(ConfigError, match="rudder_angle_deg"):
            build_params(BSeriesRudderParams, {"rudder_angle_deg": bad}, "scene")


def test_rudder_size_and_rotation_about_stock():
    out0 = run_stage(BSeriesRudderScene, {**SMALL, "rudder_angle_deg": 0.0}, {})
    out30 = run_stage(BSeriesRudderScene, {**SMALL, "rudder_angle_deg": 30.0}, {})
    V0, _ = obstacle(out0["obstacles"], "rudder")
    V30, _ = obstacle(out30["obstacles"], "rudder")
    ext = V0.max(0) - V0.min(0)
    assert np.allclose(ext, [0.82, 0.18 * 0.82, 1.3], rtol=0.01, atol=1e-3), ext
    # the stock (30 % chord from the LE) stays fixed; the trailing edge swings toward +y
    le = V0[np.argmin(V0[:, 0])]
    stock = le[0] + 0.3 * 0.82
    d0 = np.hypot(V0[:, 0] - stock, V0[:, 1])
    d30 = np.hypot(V30[:, 0] - stock, V30[:, 1])
    assert np.allclose(d0, d30, atol=1e-9)
    assert V30[np.argmax(V30[:, 0]), 1] > 0.2
    assert np.allclose(V0[:, 2], V30[:, 2])


def point_mesh_distance(P, V, F):
    """Exact distances from points to a triangle mesh (fcl, a point as a tiny sphere)."""
    m = fcl.BVHModel()
    m.beginModel(len(V), len(F))
    m.addSubModel(V.astype(np.float64), F.astype(np.int32))
    m.endModel()
    mesh = fcl.CollisionObject(m, fcl.Transform())
    out = []
    for p in P:
        ball = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(np.asarray(p, float)))
        out.append(fcl.distance(ball, mesh, fcl.DistanceRequest(), fcl.DistanceResult()))
    return np.maximum(np.array(out), 0.0)


def test_root_vertices_lie_on_the_hub(scene):
    surfaces, obstacles = scene
    Vh, Fh = obstacle(obstacles, "hub")
    r_hub = 0.18 * D / 2
    for name, V, F, R in zip(surfaces.names, surfaces.vertices, surfaces.faces, surfaces.root_vertices):
        P = V[R]
        assert np.allclose(np.hypot(P[:, 1], P[:, 2]), r_hub, atol=1e-9), name
        assert np.all(np.abs(P[:, 0]) <= 0.13), name  # inside the cylindrical part of the hub
        assert point_mesh_distance(P, Vh, Fh).max() < 1e-3, name
        # the root curve is the surface's whole boundary (the blade is open only at the hub)
        loops = val.boundary_loops(F)
        assert len(loops) == 1 and set(loops[0].tolist()) == set(R.tolist()), name


def test_surface_is_the_blade_above_the_hub(scene):
    surfaces, obstacles = scene
    V, _ = obstacle(obstacles, "prop_blade_0")
    S = surfaces.vertices[0]
    assert np.hypot(S[:, 1], S[:, 2]).min() >= 0.18 * D / 2 - 1e-9
    # every surface vertex is a vertex of the obstacle blade (same geometry)
    assert cKDTree(V).query(S)[0].max() < 1e-12


def test_geodesics_on_blade_are_sane(scene):
    import potpourri3d as pp3d

    surfaces, _ = scene
    V, F, R = surfaces.vertices[0], surfaces.faces[0], surfaces.root_vertices[0]
    edges = np.linalg.norm(V[F[:, [1, 2, 0]]] - V[F], axis=-1)
    assert np.median(edges) < 0.015  # ~1 cm resolution
    phi = pp3d.MeshHeatMethodDistanceSolver(V, F).compute_distance_multisource(R.tolist())
    span = (D / 2) * (1 - 0.18)
    tip = np.argmax(np.hypot(V[:, 1], V[:, 2]))
    assert span <= phi[tip] <= 1.25 * span, (phi[tip], span)
    assert np.all(phi[R] < 0.005)


def test_blade_and_face_selection():
    both = run_stage(BSeriesRudderScene, {**SMALL, "blades": [1]}, {})["surfaces"]
    assert both.names == ["blade_1"]
    parts = {}
    for face in ("pressure", "suction"):
        s = run_stage(BSeriesRudderScene, {**SMALL, "blades": [1], "faces": face}, {})["surfaces"]
        assert s.names == [f"blade_1_{face}"]
        V, F, R = s.vertices[0], s.faces[0], s.root_vertices[0]
        m = trimesh.Trimesh(V, F, process=False)
        parts[face] = (len(F), float(np.average(m.face_normals[:, 0], weights=m.area_faces)))
        assert len(R) >= 12 and np.allclose(np.hypot(V[R, 1], V[R, 2]), 0.18 * D / 2)
    assert parts["pressure"][0] + parts["suction"][0] == len(both.faces[0])
    assert parts["pressure"][1] > 0.3  # the pressure face looks aft (+x), toward the rudder
    assert parts["suction"][1] < -0.3  # the suction back looks forward (−x), toward the hull
    with pytest.raises(ConfigError, match="blades"):
        build_params(BSeriesRudderParams, {"blades": [3]}, "scene")
    with pytest.raises(ConfigError, match="faces"):
        build_params(BSeriesRudderParams, {"faces": "top"}, "scene")


def test_no_go_regions(scene):
    _, obstacles = scene
    regions = {r["name"]: r for r in obstacles.no_go}
    assert set(regions) == {"hull_behind_propeller", "above_rudder"}

    def forbidden(P):
        bad = np.zeros(len(P), bool)
        for r in obstacles.no_go:
            bad |= P @ np.asarray(r["normal"]) > r["offset"]
        return bad

    for name, V, _ in zip(obstacles.names, obstacles.vertices, obstacles.faces):
        P = V[V[:, 0] >= -0.13] if name == "hub" else V  # the shaft runs into the hull by design
        assert not forbidden(P).any(), name
    Vr, _ = obstacle(obstacles, "rudder")
    assert regions["above_rudder"]["offset"] == pytest.approx(Vr[:, 2].max() + 0.1)
    assert -regions["hull_behind_propeller"]["offset"] == pytest.approx(-0.13 - 0.25)
    Vh, _ = obstacle(obstacles, "hub")
    assert forbidden(Vh[[np.argmin(Vh[:, 0])]]).all()  # the shaft's forward end is in the hull
    json.dumps(obstacles.no_go)


def test_bad_geometry_params_are_config_errors():
    with pytest.raises(ConfigError, match="hub_length_m"):
        run_stage(BSeriesRudderScene, {**SMALL, "hub_length_m": 0.1}, {})
    with pytest.raises(ConfigError, match="shaft_radius_m"):
        build_params(BSeriesRudderParams, {"shaft_radius_m": 0.1}, "scene")
    with pytest.raises(ConfigError, match="overlap"):
        run_stage(BSeriesRudderScene, {**SMALL, "ear": 1.05, "hub_ratio": 0.1, "pitch_ratio": 0.5,
                                       "hub_length_m": 0.5, "shaft_radius_m": 0.03}, {})


def test_b_series_tables_at_knots():
    x = np.array([0.2, 0.3, 0.5, 0.7, 0.9])
    assert np.allclose(bs.k_factor(x), [1.633, 1.832, 2.120, 2.168, 1.657])
    assert np.allclose(bs.t_over_d(x), [0.0406, 0.0359, 0.0265, 0.0171, 0.0077])
    assert np.allclose(bs.a_over_c(x), [0.616, 0.611, 0.583, 0.526, 0.400])
    assert bs.k_factor(np.array([1.0]))[0] == 0.0
    u = np.linspace(0, 1, 2001)
    assert u[np.argmax(bs.thickness_form(u, 0.389))] == pytest.approx(0.389, abs=2e-3)
    assert bs.thickness_form(u, 0.389).max() == pytest.approx(0.5, abs=1e-6)
    assert u[np.argmax(bs.a08_meanline(u))] == pytest.approx(0.5, abs=0.06)


def test_export_and_log(tmp_path):
    import rerun as rr

    out = run_stage(BSeriesRudderScene, {**SMALL, "blades": [0, 2]}, {})
    stage = BSeriesRudderScene(build_params(BSeriesRudderParams, SMALL, "scene"))
    written = stage.export(out, tmp_path)
    names = sorted(p.name for p in written)
    assert names == sorted(["blade_0.stl", "blade_2.stl", "prop_blade_0.stl", "prop_blade_1.stl",
                            "prop_blade_2.stl", "hub.stl", "rudder.stl", "no_go.json"])
    assert all(p.parent == tmp_path / "scene" for p in written)
    hub = trimesh.load(tmp_path / "scene" / "hub.stl")
    assert hub.is_watertight
    doc = json.loads((tmp_path / "scene" / "no_go.json").read_text())
    assert doc["regions"] == out["obstacles"].no_go
    rec = rr.RecordingStream("test_scene", recording_id="test_scene")
    rec.save(str(tmp_path / "scene.rrd"))
    stage.log(out, rec, "scene")
    rec.flush()
    assert (tmp_path / "scene.rrd").stat().st_size > 10_000


def test_generator_checks_are_the_shared_ones():
    s, o, _, warnings = generate(build_params(BSeriesRudderParams, SMALL, "scene"))
    assert warnings == []
    for V, F in zip(s.vertices, s.faces):
        assert not val.degenerate_faces(V, F).any()


# ------------------------------------------------------------- Z = 3 … 7 and real sizes (#23)
def test_b_series_z4_tables_at_knots():
    """Z ≥ 4 takes the Z ≥ 4 series (Oosterveld & van Oossanen 1975, Table 1); t/D = A_r − Z·B_r."""
    x = np.array([0.2, 0.3, 0.5, 0.7, 0.9])
    for z in (4, 5, 7):
        assert np.allclose(bs.k_factor(x, z), [1.662, 1.882, 2.152, 2.144, 1.582])
        assert np.allclose(bs.a_over_c(x, z), [0.617, 0.613, 0.586, 0.524, 0.351])
        assert np.allclose(bs.b_over_c(x, z), [0.350, 0.350, 0.355, 0.443, 0.500])
    assert np.allclose(bs.t_over_d(x, 5), [0.0526 - 0.02, 0.0464 - 0.0175, 0.0340 - 0.0125, 0.0216 - 0.0075,
                                           0.0092 - 0.0025])
    with pytest.raises(ConfigError, match="n_blades = 8"):
        bs.k_factor(x, 8)


def test_five_blades_evenly_spaced_and_blade_numbers_checked():
    s, o, _, _ = generate(build_params(BSeriesRudderParams, {**SMALL, "n_blades": 5, "ear": 0.6, "pitch_ratio": 1.0,
                                                             "blades": [0, 4]}, "scene"))
    assert o.names[:5] == [f"prop_blade_{k}" for k in range(5)] and o.names[5:] == ["hub", "rudder"]
    assert s.names == ["blade_0", "blade_4"]
    tips = []
    for V in o.vertices[:5]:
        far = V[np.argmax(np.hypot(V[:, 1], V[:, 2]))]
        tips.append(np.degrees(np.arctan2(far[1], far[2])))
    gaps = np.diff(np.unwrap(np.radians(tips))) % (2 * np.pi)
    assert np.allclose(np.degrees(gaps), 72.0, atol=2.0)
    with pytest.raises(ConfigError, match=r"blades = \[5\].*n_blades = 5"):
        build_params(BSeriesRudderParams, {"n_blades": 5, "blades": [5]}, "scene")
    with pytest.raises(ConfigError, match="n_blades"):
        build_params(BSeriesRudderParams, {"n_blades": 8, "blades": [0]}, "scene")


def test_scale_lengths_gives_a_geometrically_similar_scene():
    """With scale_lengths, the scene at 2·D is the paper's scene ×2, vertex for vertex (same stations)."""
    base = {**SMALL, "scale_lengths": True, "rudder_angle_deg": 12.0}
    s1, o1, w1, _ = generate(build_params(BSeriesRudderParams, {**base, "diameter_m": 0.8}, "scene"))
    s2, o2, w2, _ = generate(build_params(BSeriesRudderParams, {**base, "diameter_m": 1.6}, "scene"))
    rud = o1.names.index("rudder")  # its span is meshed every 10 cm whatever its size: compare its box
    for k, (a, b) in enumerate(zip(o1.vertices + s1.vertices, o2.vertices + s2.vertices)):
        if k == rud:
            assert np.allclose(2.0 * a.min(0), b.min(0)) and np.allclose(2.0 * a.max(0), b.max(0))
        else:
            assert np.allclose(2.0 * a, b, atol=1e-9)
    assert w2["x_stock"] == pytest.approx(2 * w1["x_stock"])
    for r1, r2 in zip(o1.no_go, o2.no_go):
        assert r2["offset"] == pytest.approx(2 * r1["offset"])
    plain, _, _, _ = generate(build_params(BSeriesRudderParams, {**SMALL, "rudder_angle_deg": 12.0}, "scene"))
    assert content_digest(plain) == content_digest(s1)  # at the paper's D, scaling changes nothing


def test_ship_preset_configs_compose_and_scale():
    """scene=bseries_ship_1m6 (the ship design at D = 1.6 m): 5 blades, ~2.5 m² of blade faces,
    ~2 cm edges; bseries_ship is the same design at 6 m (~35 m², measured in docs/examples.md)."""
    from pathlib import Path

    import yaml

    cfg_dir = Path(__file__).resolve().parents[3] / "configs" / "scene"
    base = yaml.safe_load((cfg_dir / "bseries_rudder.yaml").read_text())
    for name, d in (("bseries_ship", 6.0), ("bseries_ship_3m2", 3.2), ("bseries_ship_1m6", 1.6)):
        over = yaml.safe_load((cfg_dir / f"{name}.yaml").read_text())
        assert over["diameter_m"] == d and over["n_blades"] == 5 and over["scale_lengths"] is True
    over.pop("defaults")
    vals = {k: v for k, v in {**base, **over}.items() if k != "plugin"}
    s, o, _, warn = generate(build_params(BSeriesRudderParams, vals, "scene"))
    assert len(s.names) == 5 and not warn
    area = 0.0
    for V, F in zip(s.vertices, s.faces):
        area += 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    assert 2.3 < area < 2.7
    V, F = s.vertices[0], s.faces[0]
    edges = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1)
    assert 0.01 < np.median(edges) < 0.03
