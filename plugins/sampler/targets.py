"""Sampler ``targets``: the user's own target points (or another planner's target poses).

A CSV file in one of two layouts (found from its header; ``#`` lines are comments):

* poses, the format of a published joint-space coverage planner:
  ``time,target-POS_X,target-POS_Y,target-POS_Z,target-ROT_X,target-ROT_Y,target-ROT_Z,target-ROT_W``
  (position and a unit quaternion x, y, z, w of the tool pose; ``pose_axis`` names the tool
  axis that points into the surface, so the outward surface normal is minus that axis);
* points: ``x,y,z`` with optional ``nx,ny,nz`` (an outward normal, any length).

**Tolerances** a file may state: for the whole file in comment lines ``# tau_p_m: 0.002``
(position tolerance τ_p [m]) and ``# tau_o: 0.1`` (orientation tolerance on |σ_t·n + 1|), and
per target in optional extra columns ``tau_p_m`` and ``tau_o`` (a row's value wins over the
file's). The run's tolerances (``paper.tau_p_m``, ``paper.tau_o``: IK (2b, 2c), the connections
(4a) and the verifier use them) must be at least as strict as the strictest the file asks
for, or the run is refused before anything is computed, naming the line and the override to
use; a plan never meets a file's tolerances more loosely than it states them.

Every target is projected onto the closest surface to clean (its closest triangle), and a
target farther than ``max_offset_m`` from every surface is refused with its row and distance.
The sample's normal is the mesh's normal where the target lands (the rule of every sampler:
``geodesic.face_normals``, the verifier's), so the planner and the verifier agree on it; a
given normal or pose axis only has to agree with that side of the surface (within
``max_normal_angle_deg``), otherwise the file is refused: it describes the other side, or a
mesh whose triangles face the other way. φ (the geodesic distance from the root curve, for the
isoline cost and the metrics) is computed with the heat method as for the other samplers.
The rest of the pipeline is unchanged; the points keep the file's order within each surface.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.sampler import geodesic, viz
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.sampler.isoline import assemble
from propcover.plugins.scene.artifacts import SurfaceSet

POSE_COLUMNS = ["time", "target-POS_X", "target-POS_Y", "target-POS_Z",
                "target-ROT_X", "target-ROT_Y", "target-ROT_Z", "target-ROT_W"]
TOLERANCES = ("tau_p_m", "tau_o")
AXES = {"x": (0, 1.0), "-x": (0, -1.0), "y": (1, 1.0), "-y": (1, -1.0), "z": (2, 1.0), "-z": (2, -1.0)}


@dataclass
class TargetsParams:
    """Target points or poses from a CSV file, projected onto the surfaces to clean."""

    path: str = param("", help="CSV of targets: pose rows (time,target-POS_X..Z,target-ROT_X..W) or x,y,z[,nx,ny,nz]")
    units_scale: float = param(1.0, gt=0.0, help="multiplies the file's positions into metres (0.001 for mm)")
    pose_axis: str = param("z", choices=tuple(sorted(AXES)), help="pose files: the tool axis pointing into the surface")
    max_offset_m: float = param(0.005, gt=0.0, help="refuse a target farther than this from every surface [m]")
    max_normal_angle_deg: float = param(60.0, gt=0.0, le=90.0,
                                        help="refuse a given normal / pose axis more than this off the mesh normal")
    spacing_m: float = param(0.0, ge=0.0, help="h: nominal spacing [m] for the connectivity radii; 0 = the median "
                                               "nearest-neighbour distance of the targets")
    refine_edge_factor: float = param(0.25, gt=0.0, le=1.0, help="φ mesh refinement: max edge = this × h")
    heat_t_coef: float = param(1.0, gt=0.0, help="heat-method time step factor (potpourri3d t_coef)")
    heat_robust: bool = param(False, help="potpourri3d robust heat method (intrinsic Delaunay), for poor meshes")
    crease_angle_deg: float = param(60.0, gt=0.0, le=180.0, help="normals smoothed only over faces within this angle")
    rim_tol_m: float = param(2e-4, ge=0.0, help="a point this close to a face across a crease is on a sharp rim [m]")
    rim_inset_m: float = param(1e-3, gt=0.0, help="a rim point is moved this far onto one face [m]")
    tau_p_m: float = param(0.005, gt=0.0, link="paper.tau_p_m", help="τ_p of the run: the file's must not be stricter [m]")
    tau_o: float = param(0.2, gt=0.0, le=2.0, link="paper.tau_o", help="τ_o of the run: the file's must not be stricter")


@dataclass
class TargetFile:
    """Positions (K, 3) [m], optional outward normals (K, 3) (unit; None: not given) and the
    file's row number of each target (1-based, for messages)."""

    points: np.ndarray
    normals: np.ndarray | None
    rows: np.ndarray
    layout: str  # "poses" | "points"
    #: per target, the tolerances the file asks for (its column, else its ``# tau_...:`` line; inf: none)
    tau_p_m: np.ndarray | None = None
    tau_o: np.ndarray | None = None
    #: where a ``# tau_...:`` line states one for the whole file: its line number (0: a column, or not stated)
    header_lines: dict | None = None


def quaternion_axis(q: np.ndarray, axis: str) -> np.ndarray:
    """Column ``axis`` (e.g. "-z") of the rotation matrices of unit quaternions q (K, 4) = (x, y, z, w)."""
    x, y, z, w = q.T
    R = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=1)  # (K, 3 rows, 3 cols)
    col, sign = AXES[axis]
    return sign * R[:, :, col]


def read_targets(path: str | Path, units_scale: float = 1.0, pose_axis: str = "z") -> TargetFile:
    """Parse a target file (module doc); InputError naming the file, row and value on bad input."""
    p = Path(path).expanduser()
    if not str(path):
        raise InputError("sampler/targets.path is empty: name the CSV file of targets")
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"target file {str(p)!r} is unreadable: {exc.strerror or exc}") from None
    lines = [(k + 1, ln) for k, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]
    stated, stated_at = {}, {}
    for k, ln in enumerate(text.splitlines()):
        body = ln.strip().lstrip("#").strip()
        if ln.lstrip().startswith("#") and ":" in body and body.split(":", 1)[0].strip() in TOLERANCES:
            key, value = (t.strip() for t in body.split(":", 1))
            try:
                stated[key] = float(value)
            except ValueError:
                raise InputError(f"target file {str(p)!r} line {k + 1}: {key} must be a number, got {value!r}") from None
            if not stated[key] > 0:
                raise InputError(f"target file {str(p)!r} line {k + 1}: {key} = {value} must be > 0")
            stated_at[key] = k + 1
    if len(lines) < 2:
        raise InputError(f"target file {str(p)!r} has no header and data rows")
    header = [h.strip() for h in next(csv.reader(io.StringIO(lines[0][1])))]
    if header[:len(POSE_COLUMNS)] == POSE_COLUMNS:
        layout, cols = "poses", POSE_COLUMNS[1:]
    elif header[:3] == ["x", "y", "z"]:
        layout = "points"
        cols = ["x", "y", "z"] + (["nx", "ny", "nz"] if header[3:6] == ["nx", "ny", "nz"] else [])
    else:
        raise InputError(f"target file {str(p)!r}: header {','.join(header)!r} is neither "
                         f"{','.join(POSE_COLUMNS)!r} nor 'x,y,z[,nx,ny,nz]'")
    cols += [c for c in TOLERANCES if c in header]
    idx = [header.index(c) for c in cols]
    rows, vals = [], []
    for row_no, ln in lines[1:]:
        fields = next(csv.reader(io.StringIO(ln)))
        try:
            v = [float(fields[i]) for i in idx]
        except (IndexError, ValueError):
            raise InputError(f"target file {str(p)!r} line {row_no}: expected numbers in columns {cols}, got "
                             f"{ln.strip()!r}") from None
        if not np.all(np.isfinite(v)):
            raise InputError(f"target file {str(p)!r} line {row_no}: non-finite value in {ln.strip()!r}")
        rows.append(row_no)
        vals.append(v)
    V = np.array(vals, dtype=np.float64)
    P = V[:, :3] * float(units_scale)
    N = None
    if layout == "poses":
        q = V[:, 3:7]
        qn = np.linalg.norm(q, axis=1)
        bad = np.flatnonzero(np.abs(qn - 1.0) > 1e-3)
        if len(bad):
            raise InputError(f"target file {str(p)!r} line {rows[bad[0]]}: the quaternion {q[bad[0]].tolist()} is not "
                             f"a unit quaternion (norm {qn[bad[0]]:.4f}; {len(bad)} such rows)")
        N = -quaternion_axis(q / qn[:, None], pose_axis)  # the tool points into the surface along pose_axis
    elif len(cols) == 6:
        n = V[:, 3:6]
        nn = np.linalg.norm(n, axis=1)
        bad = np.flatnonzero(nn < 1e-12)
        if len(bad):
            raise InputError(f"target file {str(p)!r} line {rows[bad[0]]}: the normal is zero")
        N = n / nn[:, None]
    tol = {}
    for key in TOLERANCES:
        t = np.full(len(V), stated.get(key, np.inf))
        if key in cols:
            t = V[:, cols.index(key)].copy()
            bad = np.flatnonzero(~(t > 0))
            if len(bad):
                raise InputError(f"target file {str(p)!r} line {rows[bad[0]]}: {key} = {t[bad[0]]:g} must be > 0")
        tol[key] = t
    tol["tau_p_m"] = tol["tau_p_m"] * (float(units_scale) if "tau_p_m" in cols else 1.0)  # a column is in file units
    return TargetFile(P, N, np.asarray(rows, dtype=np.int64), layout, tol["tau_p_m"], tol["tau_o"],
                      {k: 0 if k in cols else stated_at.get(k, 0) for k in TOLERANCES})


def check_tolerances(targets: TargetFile, tau_p_m: float, tau_o: float, label: str) -> list[str]:
    """ConfigError unless the run's tolerances are at least as strict as every target's;
    returns a note of what the file asks for (nothing if it states no tolerance)."""
    notes = []
    for key, run, unit in (("tau_p_m", tau_p_m, " m"), ("tau_o", tau_o, "")):
        t = getattr(targets, key)
        if t is None or not np.isfinite(t).any():
            continue
        k = int(np.argmin(t))
        where = f"line {targets.header_lines.get(key) or targets.rows[k]}"
        if run > t[k] + 1e-12:
            raise ConfigError(f"target file {label!r} asks for {key} ≤ {t[k]:g}{unit} ({where}), but the run's is "
                              f"{run:g}{unit}: run with paper.{key}={t[k]:g} (IK, the connections and the verifier "
                              f"use it)")
        notes.append(f"{key} ≤ {t[k]:g}{unit} asked by the file ({where}), met by the run's {run:g}{unit}")
    return notes


def _closest(V: np.ndarray, F: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(closest points (K, 3), triangle ids (K,), distances (K,)) of P on the mesh (Open3D)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(V, np.float32)), o3d.core.Tensor(np.asarray(F, np.uint32)))
    res = scene.compute_closest_points(o3d.core.Tensor(np.asarray(P, np.float32)))
    tri = res["primitive_ids"].numpy().astype(np.int64)
    # the closest point again in float64 on that triangle (Open3D answers in float32)
    from propcover.contact.surface import closest_on_triangles

    T = np.asarray(V, np.float64)[np.asarray(F)[tri]]
    Q, _ = closest_on_triangles(np.asarray(P, np.float64), T[:, 0], T[:, 1], T[:, 2])
    return Q, tri, np.linalg.norm(Q - P, axis=1)


def project_targets(targets: TargetFile, surfaces: SurfaceSet, p: TargetsParams, label: str) -> list[dict]:
    """Per surface: the targets that land on it (closest surface), projected, with normals and φ."""
    K = len(targets.points)
    if not surfaces.names:
        raise InputError("sampler/targets: the scene has no surface to clean to project the targets onto")
    best = np.full(K, np.inf)
    which = np.zeros(K, dtype=np.int64)
    landing = []  # per surface: every target's closest point on it
    for i, (V, F) in enumerate(zip(surfaces.vertices, surfaces.faces)):
        Q, _, d = _closest(V, F, targets.points)
        landing.append(Q)
        closer = d < best
        best[closer], which[closer] = d[closer], i
    far = np.flatnonzero(best > p.max_offset_m)
    if len(far):
        k = int(far[np.argmax(best[far])])
        raise InputError(f"target file {label!r}: {len(far)} of {K} targets lie farther than max_offset_m = "
                         f"{p.max_offset_m:g} m from every surface to clean; the farthest, line {targets.rows[k]} at "
                         f"{targets.points[k].round(4).tolist()}, is {best[k]:.4f} m away. Check units_scale "
                         f"(now {p.units_scale:g}) and the scene's frame, or raise max_offset_m")
    h = p.spacing_m or _median_spacing(targets.points)
    out = []
    for i, (name, V, F, root) in enumerate(zip(surfaces.names, surfaces.vertices, surfaces.faces,
                                               surfaces.root_vertices)):
        sel = np.flatnonzero(which == i)
        if not len(sel):
            out.append({"points": np.zeros((0, 3)), "normals": np.zeros((0, 3)), "phi": np.zeros(0),
                        "isoline_id": np.zeros(0, np.int64), "rows": np.zeros(0, np.int64), "h": h, "n_rim": 0})
            continue
        Vc, Fc, _ = geodesic.check_mesh(name, V, F, root)
        on = geodesic.face_normals(Vc, Fc, landing[i][sel], p.crease_angle_deg, p.rim_tol_m, p.rim_inset_m)
        if targets.normals is not None:
            cos = np.einsum("ij,ij->i", on.normals, targets.normals[sel])
            lim = np.cos(np.radians(p.max_normal_angle_deg))
            bad = np.flatnonzero(cos < lim)
            if len(bad):
                k = int(bad[np.argmin(cos[bad])])
                what = "pose axis (minus pose_axis)" if targets.layout == "poses" else "normal"
                raise InputError(
                    f"target file {label!r}: {len(bad)} of {len(sel)} targets on {name!r} have a {what} more than "
                    f"max_normal_angle_deg = {p.max_normal_angle_deg:g}° off the surface's outward normal; line "
                    f"{targets.rows[sel[k]]} is {np.degrees(np.arccos(np.clip(cos[k], -1, 1))):.1f}° off. "
                    + ("The targets face the other side: check pose_axis (now "
                       f"{p.pose_axis!r}) or the mesh's triangle orientation" if cos[k] < 0 else
                       "Raise max_normal_angle_deg if the tilt is intended"))
        field = geodesic.surface_field(name, V, F, root, p.refine_edge_factor * h, p.heat_t_coef, p.heat_robust)
        Qf, tri, _ = _closest(field.vertices, field.faces, on.points)
        bary = np.clip(geodesic.barycentric(field.vertices, field.faces, tri, Qf), 0.0, 1.0)
        bary /= bary.sum(axis=1, keepdims=True)
        phi = (bary * field.phi[field.faces[tri]]).sum(axis=1)
        out.append({"points": on.points, "normals": on.normals, "phi": phi, "isoline_id": np.full(len(sel), -1, np.int64),
                    "rows": targets.rows[sel], "h": h, "n_rim": int(on.on_rim.sum()), "offset_max": float(best[sel].max())})
    return out


def _median_spacing(P: np.ndarray) -> float:
    """Median distance of each target to its nearest other target [m]."""
    from propcover.plugins.scene.point_cloud import median_spacing

    if len(P) < 2:
        raise InputError("sampler/targets: one target is not a coverage task; give more, or spacing_m")
    h = median_spacing(P)
    if not h > 0:
        raise InputError("sampler/targets: the targets coincide (median spacing 0); remove duplicates or set spacing_m")
    return h


@register
class TargetsSampler(Stage):
    family = "sampler"
    name = "targets"
    version = "1"
    description = "the user's target points or poses (CSV), projected onto the surfaces to clean"
    Params = TargetsParams
    inputs = {"surfaces": SurfaceSet}
    outputs = {"samples": Samples}

    def input_files(self):
        """The target file's content is part of the cache key."""
        return [Path(self.params.path)] if self.params.path else []

    def validate(self) -> None:
        """Read and parse the target file, and check its tolerances, before any node is computed."""
        p = self.params
        check_tolerances(read_targets(p.path, p.units_scale, p.pose_axis), p.tau_p_m, p.tau_o, p.path)

    def run(self, inputs, ctx):
        p = self.params
        s: SurfaceSet = inputs["surfaces"]
        targets = read_targets(p.path, p.units_scale, p.pose_axis)
        for msg in check_tolerances(targets, p.tau_p_m, p.tau_o, p.path):
            ctx.note(msg)
        parts = project_targets(targets, s, p, p.path)
        h = parts[0]["h"]
        for n, r in zip(s.names, parts):
            if len(r["points"]):
                ctx.note(f"{n}: {len(r['points'])} targets ({targets.layout}), projected by at most "
                         f"{1000 * r['offset_max']:.2f} mm" + (f", {r['n_rim']} moved off a sharp rim" if r["n_rim"] else ""))
        if not p.spacing_m:
            ctx.note(f"spacing h = {h:.4f} m (median nearest-neighbour distance of the targets; set sampler.spacing_m "
                     f"to fix it)")
        return {"samples": assemble(s, parts, h)}

    def log(self, outputs, rec, path):
        viz.log_samples(outputs["samples"], rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        return viz.plot_samples(outputs["samples"], folder, "samples_targets")
