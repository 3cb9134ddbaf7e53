"""robot/uvms and robot/urdf: contract, geometry facts, and bad-input errors."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import build_params
from propcover.core.testing import StageContract, run_stage
from propcover.plugins.scene.artifacts import SurfaceSet
from propcover.plugins.robot.kinematics import Kinematics
from propcover.plugins.robot.user_urdf import URDFRobot
from propcover.plugins.robot.uvms import UVMSParams, UVMSRobot, build_uvms_spec

DATA = Path(__file__).parent / "data"
ARM = str(DATA / "testarm.urdf")
NO_SURFACES = {"surfaces": SurfaceSet.empty()}


class TestUVMSContract(StageContract):
    stage_cls = UVMSRobot
    params = {"d_safe_m": 0.5}

    def make_inputs(self):
        return {"surfaces": SurfaceSet.empty()}


class TestURDFContract(StageContract):
    stage_cls = URDFRobot
    params = {"urdf_path": ARM, "tool_frame": "tip", "vehicle_frame": "base", "floating_base": False}

    def make_inputs(self):
        return {"surfaces": SurfaceSet.empty()}


def test_uvms_chart_limits_and_paper_numbers():
    spec = build_uvms_spec(UVMSParams())
    assert spec.dof_names == ["x", "y", "z", "roll", "pitch", "yaw", "axis_e", "axis_d", "axis_c", "axis_b"]
    assert spec.d_safe_m == 0.5 and spec.tool_radius_m == 0.05
    assert np.allclose(spec.vel_max, [0.1] * 3 + [0.1] * 3 + [0.5] * 4)
    assert np.allclose(spec.acc_max, [0.05] * 6 + [0.5] * 4)
    kin = Kinematics(spec)
    assert kin.within_limits(spec.home)
    # l4 = 0.20 m from the elbow joint to the cleaning surface, along the forearm
    T_elbow = kin.frame_pose(spec.home, "m2_1_3_link")
    T_b = kin.frame_pose(spec.home, "m1_link")
    p_t, n_t = kin.tool_pose(spec.home)
    assert abs(np.dot(p_t - T_elbow[:3, 3], T_b[:3, 2]) - 0.20) < 1e-9
    assert np.allclose(n_t, T_b[:3, 2])  # tool x along the forearm / wrist-roll axis


def test_uvms_d_safe_is_feasible():
    spec = build_uvms_spec(UVMSParams())
    kin = Kinematics(spec)
    rng = np.random.default_rng(0)
    X = np.zeros((20000, 10))
    X[:, 6:] = rng.uniform(spec.pos_lower[6:], spec.pos_upper[6:], (20000, 4))
    c = kin.clearance(X)
    assert c.max() > 0.85  # tool reaches ~0.88 m ahead of the hull centre
    assert (c >= spec.d_safe_m).mean() > 0.5
    # clearance does not depend on the vehicle pose
    X[:, :6] = rng.uniform(spec.pos_lower[:6], spec.pos_upper[:6], (20000, 6))
    assert np.allclose(kin.clearance(X), c)


def sample_primitive(p, n: int, rng) -> np.ndarray:
    """Points (n + corners/rim, 3) in the link frame: uniform in the primitive's volume plus
    its extreme points (box corners, cylinder rims), where a cover is tightest."""
    if p.kind == "box":
        s = np.asarray(p.dims)
        local = rng.uniform(-0.5, 0.5, (n, 3)) * s
        corners = np.array([[i, j, k] for i in (-.5, .5) for j in (-.5, .5) for k in (-.5, .5)]) * s
        local = np.r_[local, corners]
    elif p.kind == "cylinder":
        r, L = p.dims
        th = rng.uniform(0, 2 * np.pi, n)
        rr = r * np.sqrt(rng.uniform(0, 1, n))
        local = np.c_[rr * np.cos(th), rr * np.sin(th), rng.uniform(-L / 2, L / 2, n)]
        ang = np.linspace(0, 2 * np.pi, 721)
        rims = [np.c_[r * np.cos(ang), r * np.sin(ang), np.full(len(ang), z)] for z in (-L / 2, L / 2)]
        local = np.r_[local, *rims]
    elif p.kind == "sphere":
        v = rng.normal(size=(n, 3))
        local = v / np.linalg.norm(v, axis=1, keepdims=True) * p.dims[0] * rng.uniform(0, 1, (n, 1)) ** (1 / 3)
    else:
        lo, hi = np.asarray(p.dims[:3]), np.asarray(p.dims[3:])
        local = rng.uniform(lo, hi, (n, 3))
    return local @ p.R.T + p.xyz


def assert_cover_contains_primitives(urdf: str, frames, centres, radii, exclude=(), n: int = 20000) -> int:
    """Every sampled point of every URDF collision primitive lies in a sphere of its link."""
    from propcover.plugins.robot.spheres import collision_primitives

    rng = np.random.default_rng(7)
    frames = np.asarray(frames)
    prims = collision_primitives(urdf, exclude_links=tuple(exclude))
    for p in prims:
        pts = sample_primitive(p, n, rng)
        own = frames == p.link
        c, r = np.asarray(centres)[own], np.asarray(radii)[own]
        gap = (np.linalg.norm(pts[:, None, :] - c[None], axis=2) - r[None]).min(axis=1)
        worst = int(np.argmax(gap))
        assert gap[worst] <= 1e-12, (f"link {p.link} <{p.kind} {p.dims}>: point {pts[worst]} is "
                                     f"{gap[worst] * 1000:.3f} mm outside the sphere cover")
    return len(prims)


def test_uvms_spheres_contain_every_exported_collision_primitive():
    """One body: the planner's spheres contain the URDF's collision geometry, tool disk included."""
    p = UVMSParams()
    spec = build_uvms_spec(p)
    assert assert_cover_contains_primitives(spec.urdf, spec.sphere_frame, spec.sphere_center,
                                            spec.sphere_radius) == 9
    # the tool's disk is in the URDF collision geometry from the face gap to its back
    from propcover.plugins.robot.spheres import collision_primitives

    tool = [q for q in collision_primitives(spec.urdf) if q.link == "tool_link"]
    u = np.array([1.0, 0.0, 0.0])
    assert max(q.front(u) for q in tool) == pytest.approx(-p.tool_face_gap_m, abs=1e-8)
    assert any(q.kind == "cylinder" and q.dims[0] == pytest.approx(p.tool_radius_m) for q in tool)
    # no tool sphere reaches past the body by more than the bulge: the contact face stays free
    idx = [i for i, f in enumerate(spec.sphere_frame) if f == "tool_link"]
    c, r = spec.sphere_center[idx], spec.sphere_radius[idx]
    assert np.max(c[:, 0] + r) <= -p.tool_face_gap_m + p.tool_cover_bulge_m + 1e-8
    for link in ("base_link", "arm2_home", "alpha_base_link", "m2_link", "m1_link"):
        assert link in spec.sphere_frame


def test_cover_fails_when_a_sphere_is_missing():
    """The containment check can fail: drop one disk sphere and a point of the disk is uncovered."""
    spec = build_uvms_spec(UVMSParams())
    idx = [i for i, f in enumerate(spec.sphere_frame) if f == "tool_link"]
    keep = np.ones(len(spec.sphere_radius), bool)
    keep[idx[3]] = False
    with pytest.raises(AssertionError, match="outside the sphere cover"):
        assert_cover_contains_primitives(spec.urdf, np.asarray(spec.sphere_frame)[keep], spec.sphere_center[keep],
                                         spec.sphere_radius[keep])


@pytest.mark.parametrize("size", [(0.1, 0.02), (0.05, 0.01), (0.025, 0.0473), (0.02, 0.3)])
@pytest.mark.parametrize("bulge", [0.002, 0.005])
def test_one_sided_cylinder_cover_contains_it_and_bulges_at_most_b(size, bulge):
    from propcover.plugins.robot.spheres import Primitive, cover_cylinder_one_sided

    r, L = size
    c, rad = cover_cylinder_one_sided(r, L, bulge, 0.025)
    assert np.max(c[:, 2] + rad) <= L / 2 + bulge + 1e-12
    prim = Primitive("x", "cylinder", (r, L), np.eye(3), np.zeros(3))
    pts = sample_primitive(prim, 30000, np.random.default_rng(3))
    assert ((np.linalg.norm(pts[:, None] - c[None], axis=2) - rad[None]).min(axis=1) <= 1e-12).all()


def test_one_sided_box_cover_contains_it():
    from propcover.plugins.robot.spheres import Primitive, cover_box_one_sided

    size = np.array([0.06, 0.03, 0.02])
    c, rad = cover_box_one_sided(size, 0.003, 0.02)
    assert np.max(c[:, 2] + rad) <= 0.01 + 0.003 + 1e-12
    pts = sample_primitive(Primitive("x", "box", tuple(size), np.eye(3), np.zeros(3)), 30000, np.random.default_rng(4))
    assert ((np.linalg.norm(pts[:, None] - c[None], axis=2) - rad[None]).min(axis=1) <= 1e-12).all()


def test_ring_cover_is_exact_on_the_disk():
    from scipy.spatial import cKDTree

    from propcover.plugins.robot.spheres import ring_cover

    rng = np.random.default_rng(5)
    for R, rho in ((0.05, 0.0114), (1.0, 0.3), (1.0, 0.05), (0.05, 0.06)):
        C = ring_cover(R, rho)
        th = rng.uniform(0, 2 * np.pi, 100000)
        rr = R * np.sqrt(rng.uniform(0, 1, 100000))
        P = np.r_[np.c_[rr * np.cos(th), rr * np.sin(th)], R * np.c_[np.cos(th), np.sin(th)]]
        d, _ = cKDTree(C).query(P)
        assert d.max() <= rho * (1 + 1e-9)


def test_uvms_hull_is_covered_by_spheres():
    spec = build_uvms_spec(UVMSParams())
    idx = [i for i, f in enumerate(spec.sphere_frame) if f == "base_link"]
    c, r = spec.sphere_center[idx], spec.sphere_radius[idx]
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.5, 0.5, (5000, 3)) * np.array([0.711, 0.394, 0.238])
    d = np.linalg.norm(pts[:, None, :] - c[None], axis=2) - r[None]
    assert np.all(d.min(axis=1) <= 1e-12)


def test_uvms_bad_params():
    with pytest.raises(ConfigError, match="pitch"):
        build_params(UVMSParams, {"rpy_lower_rad": [-1, -1.6, -3], "rpy_upper_rad": [1, 1.6, 3]}, "robot/uvms")
    with pytest.raises(ConfigError, match="home_q_rad"):
        build_params(UVMSParams, {"home_q_rad": [7, 1, 1, 1]}, "robot/uvms")
    with pytest.raises(ConfigError, match="expected 3"):
        build_params(UVMSParams, {"hull_size_m": [1, 2]}, "robot/uvms")


def test_urdf_plugin_floating_and_fixed():
    out = run_stage(URDFRobot, {"urdf_path": ARM, "tool_frame": "tip", "vehicle_frame": "base"}, NO_SURFACES)
    spec = out["robot"]
    assert spec.floating_base and len(spec.dof_names) == 10
    # continuous joint j2 without override gets ±2π
    assert spec.pos_lower[7] == pytest.approx(-2 * math.pi)
    assert set(spec.sphere_frame) == {"base", "l1", "l2", "tip"}
    kin = Kinematics(spec)
    assert kin.within_limits(spec.home)
    fixed = run_stage(URDFRobot, {"urdf_path": ARM, "tool_frame": "tip", "vehicle_frame": "base",
                                  "floating_base": False, "exclude_links": ["tip"],
                                  "extra_spheres": [{"frame": "tip", "center": [-0.02, 0, 0], "radius": 0.01}]}, NO_SURFACES)
    assert len(fixed["robot"].dof_names) == 4 and "tip" in fixed["robot"].sphere_frame
    # the user's collision geometry is contained by P_R too, the tool link covered one-sided
    assert assert_cover_contains_primitives(spec.urdf, spec.sphere_frame, spec.sphere_center, spec.sphere_radius) >= 4
    tip = [i for i, f in enumerate(spec.sphere_frame) if f == "tip"]
    assert np.max(spec.sphere_center[tip, 0] + spec.sphere_radius[tip]) <= -0.02 + 0.003 + 1e-9


def _urdf(params):
    base = {"urdf_path": ARM, "tool_frame": "tip", "vehicle_frame": "base"}
    base.update(params)
    return run_stage(URDFRobot, base, NO_SURFACES)


def test_urdf_bad_inputs(tmp_path):
    with pytest.raises(InputError, match="urdf_path is empty"):
        _urdf({"urdf_path": ""})
    with pytest.raises(InputError, match="unreadable"):
        _urdf({"urdf_path": str(tmp_path / "missing.urdf")})
    empty = tmp_path / "empty.urdf"
    empty.write_text("  \n")
    with pytest.raises(InputError, match="is empty"):
        _urdf({"urdf_path": str(empty)})
    junk = tmp_path / "junk.urdf"
    junk.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(InputError, match="junk.urdf' is not well-formed XML: no element found: line 1"):
        _urdf({"urdf_path": str(junk)})
    orphan = tmp_path / "orphan.urdf"  # well-formed, but urdfdom refuses it: its message, in ours
    orphan.write_text("<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
                      "<child link='b'/></joint></robot>")
    with pytest.raises(InputError, match=r"pinocchio cannot build.*child link \[b\] of joint \[j\] not found"):
        _urdf({"urdf_path": str(orphan)})
    with pytest.raises(InputError, match=r"tool_frame = 'tool0' is not a frame.*'tip'"):
        _urdf({"tool_frame": "tool0"})
    with pytest.raises(InputError, match="vehicle_frame = 'hull'"):
        _urdf({"vehicle_frame": "hull"})
    with pytest.raises(InputError, match="moves with a joint"):
        _urdf({"vehicle_frame": "l2"})
    with pytest.raises(ConfigError, match="joint_lower"):
        _urdf({"joint_lower": [0, 0]})
    with pytest.raises(InputError, match="lower limit"):
        _urdf({"joint_lower": [0, 0, 0, 2], "joint_upper": [1, 1, 1, 1]})
    with pytest.raises(InputError, match="extra_spheres\\[0\\].frame = 'nope'"):
        _urdf({"extra_spheres": [{"frame": "nope", "center": [0, 0, 0], "radius": 0.1}]})
    with pytest.raises(ConfigError, match="extra_spheres\\[0\\]"):
        _urdf({"extra_spheres": [{"frame": "tip"}]})
    nocol = tmp_path / "nocol.urdf"
    nocol.write_text(Path(ARM).read_text().replace("<collision>", "<visual>").replace("</collision>", "</visual>"))
    with pytest.raises(InputError, match="no <collision> geometry"):
        _urdf({"urdf_path": str(nocol)})
    mesh = tmp_path / "mesh.urdf"
    mesh.write_text(Path(ARM).read_text().replace('<sphere radius="0.04"/>', '<mesh filename="package://x/m.stl"/>'))
    with pytest.raises(InputError, match="package://"):
        _urdf({"urdf_path": str(mesh)})
    planar = tmp_path / "planar.urdf"
    planar.write_text(Path(ARM).read_text().replace('type="prismatic"', 'type="planar"'))
    with pytest.raises(InputError, match="only revolute"):
        _urdf({"urdf_path": str(planar)})


def test_urdf_mesh_collision_uses_bounding_box(tmp_path):
    import trimesh

    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(tmp_path / "b.stl")
    mesh = tmp_path / "mesh.urdf"
    mesh.write_text(Path(ARM).read_text().replace('<sphere radius="0.04"/>', '<mesh filename="b.stl"/>'))
    for params, count, reach in (({"cover_tolerance_m": 0.0}, 6, 0.0366), ({}, 48, 0.0183)):
        spec = _urdf({"urdf_path": str(mesh), **params})["robot"]
        idx = [i for i, f in enumerate(spec.sphere_frame) if f == "l2"]
        c, r = spec.sphere_center[idx], spec.sphere_radius[idx]
        assert np.allclose(c.min(axis=0) + c.max(axis=0), 0) and len(idx) == count  # 1 x 2 x 3 cells of ≤ 0.14 m,
        # or 2 x 4 x 6 within the default 2 cm (5 cm cubes reach 1.83 cm); how far past the faces:
        assert np.max(np.abs(c) + r[:, None] - np.array([0.05, 0.1, 0.15])) == pytest.approx(reach, abs=1e-3)


def test_workspace_padding_sizes_the_vehicle_box_from_the_surfaces():
    """workspace_padding_m: the vehicle position bounds are the surfaces' box ± the padding (a
    scene of any size); null keeps workspace_lower_m / upper_m; a fixed base refuses it."""
    from propcover.core.errors import ConfigError
    from propcover.core.params import build_params
    from propcover.plugins.robot.user_urdf import URDFParams

    V = np.array([[0.0, -3.0, -2.0], [1.0, 4.0, 5.0], [0.5, 0.0, 0.0]])
    surf = {"surfaces": SurfaceSet(names=["s"], vertices=[V], faces=[np.array([[0, 1, 2]])],
                                   root_vertices=[np.array([0])])}
    plain = run_stage(UVMSRobot, {}, surf)["robot"]
    assert np.allclose(plain.pos_lower[:3], -2.5) and np.allclose(plain.pos_upper[:3], 2.5)
    big = run_stage(UVMSRobot, {"workspace_padding_m": 1.5}, surf)["robot"]
    assert np.allclose(big.pos_lower[:3], [-1.5, -4.5, -3.5]) and np.allclose(big.pos_upper[:3], [2.5, 5.5, 6.5])
    assert np.array_equal(big.pos_lower[3:], plain.pos_lower[3:]) and np.array_equal(big.pos_upper[3:], plain.pos_upper[3:])
    with pytest.raises(ConfigError, match="workspace_padding_m = -1"):
        build_params(UVMSParams, {"workspace_padding_m": -1.0}, "robot")
    with pytest.raises(ConfigError, match="floating_base is false"):
        build_params(URDFParams, {"urdf_path": ARM, "floating_base": False, "workspace_padding_m": 1.0}, "robot")
    with pytest.raises(ConfigError, match="has none"):
        run_stage(UVMSRobot, {"workspace_padding_m": 1.0}, NO_SURFACES)
