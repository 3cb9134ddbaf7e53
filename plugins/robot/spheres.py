"""Collision spheres P_R from URDF collision primitives (box, cylinder, sphere, mesh).

Each primitive is replaced by spheres that *contain* it (conservative: the union of the
spheres covers the primitive and bulges out by at most a few centimetres):
* box: a grid of ceil(size / cell_m) spheres per axis, each the circumscribed sphere of
  its cell;
* cylinder (axis = local z): ceil(length / (2·radius)) spheres along the axis, each the
  circumscribed sphere of its slab;
* sphere: itself;
* mesh: the covering spheres of its axis-aligned bounding box in the link frame.
Centres are returned in the frame of the link that owns the ``<collision>`` element.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from propcover.core.errors import InputError


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    vals = [float(v) for v in text.split()]
    if len(vals) != n:
        raise InputError(f"URDF attribute {text!r}: expected {n} numbers")
    return np.array(vals)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF fixed-axis rpy -> rotation matrix R_z(y) R_y(p) R_x(r)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def cover_box(size: np.ndarray, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering an axis-aligned box of full ``size`` centred at the origin."""
    size = np.asarray(size, dtype=float)
    counts = np.maximum(1, np.ceil(size / cell_m - 1e-9)).astype(int)
    half = size / counts / 2.0
    axes = [(-size[i] / 2 + half[i] * (2 * np.arange(counts[i]) + 1)) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return g, np.full(len(g), float(np.linalg.norm(half)))


def cover_cylinder(radius: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Spheres covering a cylinder of axis z centred at the origin."""
    k = max(1, math.ceil(length / (2.0 * radius) - 1e-9))
    h = length / k / 2.0
    z = -length / 2 + h * (2 * np.arange(k) + 1)
    c = np.zeros((k, 3))
    c[:, 2] = z
    return c, np.full(k, math.hypot(radius, h))


def _mesh_bounds(el: ET.Element, urdf_dir: Path | None, link: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    fname = el.get("filename", "")
    if fname.startswith("package://"):
        raise InputError(f"link {link!r}: collision mesh {fname!r} uses a package:// URI, which cannot be "
                         f"resolved here; give a path relative to the URDF file or list spheres explicitly")
    path = Path(fname.removeprefix("file://"))
    if not path.is_absolute():
        if urdf_dir is None:
            raise InputError(f"link {link!r}: collision mesh {fname!r} is relative, but the URDF has no folder")
        path = urdf_dir / path
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"link {link!r}: collision mesh {str(path)!r} is unreadable: {exc}") from None
    if mesh.vertices.shape[0] == 0:
        raise InputError(f"link {link!r}: collision mesh {str(path)!r} is empty")
    scale = _floats(el.get("scale"), 3, 1.0)
    v = np.asarray(mesh.vertices) * scale
    return v.min(axis=0), v.max(axis=0)


def spheres_from_urdf(urdf: str, cell_m: float, exclude_links: tuple[str, ...] = (),
                      urdf_dir: Path | None = None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(frame names (S,), centres (S,3) in those frames, radii (S,)) covering all collision geometry."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise InputError(f"URDF is not valid XML: {exc}") from None
    frames: list[str] = []
    centres: list[np.ndarray] = []
    radii: list[np.ndarray] = []
    for link in root.findall("link"):
        name = link.get("name", "")
        if name in exclude_links:
            continue
        for col in link.findall("collision"):
            org = col.find("origin")
            xyz = _floats(org.get("xyz") if org is not None else None, 3)
            R = rpy_to_matrix(_floats(org.get("rpy") if org is not None else None, 3))
            geom = col.find("geometry")
            if geom is None or len(geom) == 0:
                raise InputError(f"link {name!r}: a <collision> element has no geometry")
            g = geom[0]
            if g.tag == "box":
                c, r = cover_box(_floats(g.get("size"), 3), cell_m)
            elif g.tag == "cylinder":
                c, r = cover_cylinder(float(g.get("radius", "0")), float(g.get("length", "0")))
            elif g.tag == "sphere":
                c, r = np.zeros((1, 3)), np.array([float(g.get("radius", "0"))])
            elif g.tag == "mesh":
                lo, hi = _mesh_bounds(g, urdf_dir, name)
                c, r = cover_box(hi - lo, cell_m)
                c = c + (lo + hi) / 2
            else:
                raise InputError(f"link {name!r}: unsupported collision geometry <{g.tag}>")
            centres.append(c @ R.T + xyz)
            radii.append(r)
            frames += [name] * len(r)
    if not frames:
        return [], np.zeros((0, 3)), np.zeros(0)
    return frames, np.concatenate(centres), np.concatenate(radii)
