"""scene/point_cloud: the workspace from a point cloud (a laser scan), as the paper starts (Sec. II).

Open3D turns the cloud into the scene's meshes, step by step:

1. **read** (PLY, PCD, XYZ / XYZN / PTS text; ``units_scale`` into metres), optionally
   **downsample** on a voxel grid (``voxel_m``);
2. **outliers**: statistical outlier removal (a point whose mean distance to its
   ``outlier_neighbours`` nearest neighbours is more than ``outlier_std`` standard deviations
   above the cloud's is dropped);
3. **normals**: given ones are kept, else estimated from neighbours within
   ``normal_radius_m`` (default 3 × the median point spacing);
4. **segmentation** into objects: each user region of ``objects`` (a box ``min``/``max``, a
   cylinder ``center``/``axis``/``radius``/``length``, as a hub on its shaft, or a ``label``
   of a labelled cloud: a PLY / PCD attribute ``label_field``, a text file's last column)
   takes the points inside it (first region first) as one object, a surface to clean or an
   obstacle (``role``); from the points in no region, ``planes`` RANSAC planes are taken
   out (a floor, a wall, the hull: seeded, largest first, open obstacle sheets ``plane_k``
   or dropped), and the rest is DBSCAN-clustered (clusters of at least
   ``dbscan_min_points`` within ``dbscan_eps_m``; default ε = 3 × the spacing): the
   ``rest_surfaces`` largest clusters are surfaces to clean, the others obstacles
   (``rest: obstacles``) or dropped (``rest: drop``);
5. **normals oriented** per object toward the object's ``toward`` point (the side the
   scanner, and the tool, sees: a surface's triangles face it), or away from the object's
   centroid when none is given; a two-sided surface keeps the scanner's normals when the
   cloud has them, else they point away from the centroid of the points within
   ``two_sided_radius_m`` (across the body's thickness);
6. **reconstruction**: surfaces after moving each point onto its neighbours' least-squares
   plane (``smooth_neighbours``: the scan's noise across the surface would fold small
   triangles), by Delaunay triangulation over the object's best-fit plane with long edges
   dropped (``surface_method: heightfield``, the default: a blade face or a shell is a height
   field over it, so the sheet has no folds) or by ball pivoting (``bpa``: any sheet; radii
   ``bpa_radius_factors`` × the spacing); obstacles by screened Poisson (``poisson_depth``,
   single-threaded so the bytes do not depend on the machine), trimmed to the data by
   density (``poisson_trim_quantile``) — then the largest connected part of each, and the
   checks of ``scene/files`` (a surface must be one sheet that does not cross itself; its
   root curve is its longest boundary loop, or ``root`` as for ``scene/files``).
   A **two-sided** surface (``sides: 2``: both faces of a thin body, as a blade) is split by
   which way its normals face along its thinnest axis; each face is reconstructed as above
   (smoothing never mixes the faces, so a body thinner than the noise keeps two faces), the
   faces are trimmed back where they cross each other at the thin edges, and zipped along
   their edges into one sheet; what stays open is the root, where the body meets another
   object (its boundary within ``root_gap_m`` of another object's points).

The meshes are exported like any scene's (``scene/*.stl``). What a reconstruction cannot
make into a valid mesh is refused with the object's name and what to change.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError, InputError
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.scene import validate as val
from propcover.plugins.scene.artifacts import ObstacleSet, SurfaceSet
from propcover.plugins.scene.viz import export_scene, log_scene

OBJECT_KEYS = {"name", "role", "min", "max", "center", "axis", "radius", "length", "label", "toward", "root", "sides"}
BOX_KEYS, CYLINDER_KEYS = {"min", "max"}, {"center", "axis", "radius", "length"}


@dataclass
class PointCloudSceneParams:
    """A scanned workspace: cloud file, cleaning, segmentation into objects, reconstruction."""

    path: str = param("", help="point cloud file (.ply, .pcd, .xyz, .xyzn, .pts) in the world frame")
    units_scale: float = param(1.0, gt=0.0, help="multiplies the file's coordinates into metres (0.001 for mm)")
    voxel_m: float = param(0.0, ge=0.0, help="voxel downsampling size [m] (0 = keep every point)")
    outlier_neighbours: int = param(20, ge=0, help="statistical outlier removal: neighbours per point (0 = off)")
    outlier_std: float = param(2.0, gt=0.0, help="statistical outlier removal: drop points this many std above")
    normal_radius_m: float = param(0.0, ge=0.0, help="normal estimation radius [m] (0 = 3 × median spacing)")
    objects: list[dict] = param([], help="objects by region: [{name, role: surface|obstacle, min: [x,y,z], max: "
                                         "[x,y,z] (a box) or center: [x,y,z], axis: [x,y,z], radius, length (a "
                                         "cylinder) or label: int (the points of that label), toward: [x,y,z] (the "
                                         "side to face), root, sides (surfaces)}]")
    label_field: str = param("label", help="the per-point integer attribute an object's `label` selects (PLY / PCD "
                                           "attribute; text: the last column of x y z [nx ny nz] label)")
    planes: int = param(0, ge=0, help="RANSAC planes (a floor, a wall, the hull) taken out of the points in no region "
                                      "before DBSCAN, largest first (seeded), each an open obstacle sheet plane_k "
                                      "or dropped (plane_role)")
    plane_distance_m: float = param(0.0, ge=0.0, help="RANSAC inlier distance [m] (0 = 2 × median spacing)")
    plane_min_points: int = param(200, ge=3, help="a plane with fewer inliers is not taken out (and no later one)")
    plane_role: str = param("obstacle", choices=("obstacle", "drop"), help="what a plane becomes")
    rest: str = param("obstacles", choices=("obstacles", "drop"),
                      help="points in no region: DBSCAN clusters; those not made surfaces are obstacles, or dropped")
    rest_surfaces: int = param(0, ge=0, help="the largest this many DBSCAN clusters of the rest are surfaces to "
                                             "clean (named surface_0, surface_1, ...)")
    sides: int = param(1, ge=1, le=2, help="surfaces: 1 = one sheet seen from one side; 2 = both faces of a thin "
                                           "body (a blade), zipped along its edges, open where it meets another "
                                           "object (an object's own `sides` overrides)")
    root_gap_m: float = param(0.0, ge=0.0, help="two-sided surfaces: boundary within this of another object's "
                                                "points is the root [m] (0 = 3 × median spacing)")
    two_sided_radius_m: float = param(0.03, gt=0.0, help="two-sided surfaces without scanner normals: normals point "
                                                         "away from the centroid of the points this near [m] (more "
                                                         "than the body's thickness)")
    dbscan_eps_m: float = param(0.0, ge=0.0, help="DBSCAN neighbourhood [m] (0 = 3 × median spacing)")
    dbscan_core_points: int = param(6, ge=1, help="DBSCAN: neighbours within ε that make a core point")
    dbscan_min_points: int = param(30, ge=1, help="points of the smallest obstacle cluster (smaller ones are dropped)")
    smooth_neighbours: int = param(32, ge=0, help="surfaces: each point is moved onto the least-squares plane of this "
                                                  "many neighbours before triangulating (scan noise; 0 = off)")
    surface_method: str = param("heightfield", choices=("heightfield", "bpa"),
                                help="surfaces: Delaunay triangulation over the best-fit plane (a sheet that is a "
                                     "height field over it, as a blade face or a shell), or ball pivoting (any sheet)")
    surface_spacing_factor: float = param(2.0, ge=1.0, help="surfaces: triangulate the smoothed points thinned to "
                                                            "this × the scan's spacing (longer edges: less tilt from "
                                                            "the noise left along the normal)")
    max_edge_factor: float = param(3.0, gt=1.0, help="heightfield: drop triangles with an edge longer than this × "
                                                     "the triangulated spacing")
    bpa_radius_factors: list[float] = param([1.5, 3.0, 6.0], help="ball-pivoting radii of surfaces, × median spacing")
    poisson_depth: int = param(7, ge=4, le=11, help="screened Poisson octree depth of obstacles")
    poisson_trim_quantile: float = param(0.0, ge=0.0, lt=0.5,
                                         help="obstacles: drop Poisson vertices below this density quantile (opens the mesh; 0 = keep it closed)")
    root: Any = param("largest", help="default root curve of surfaces: largest | {near: [x,y,z]}")
    no_go: list[dict] = param([], help="no-go regions: {type: box, min, max} | {type: halfspace, normal, offset}")

    def validate(self, where: str) -> None:
        if not self.bpa_radius_factors or any(not f > 0 for f in self.bpa_radius_factors):
            raise ConfigError(f"{where}.bpa_radius_factors = {self.bpa_radius_factors}: give radii factors > 0")
        for k, o in enumerate(self.objects):
            if not isinstance(o, dict) or set(o) - OBJECT_KEYS or not {"name", "role"} <= set(o):
                raise ConfigError(f"{where}.objects[{k}] = {o!r}: needs name, role and a region (and optionally "
                                  f"toward, root, sides); known keys {sorted(OBJECT_KEYS)}")
            if o["role"] not in ("surface", "obstacle"):
                raise ConfigError(f"{where}.objects[{k}].role = {o['role']!r}: surface or obstacle")
            if o.get("sides", 1) not in (1, 2):
                raise ConfigError(f"{where}.objects[{k}].sides = {o['sides']!r}: 1 or 2")
            shapes = [BOX_KEYS <= set(o), CYLINDER_KEYS <= set(o), "label" in o]
            if sum(shapes) != 1 or (not shapes[0] and BOX_KEYS & set(o)) or (not shapes[1] and CYLINDER_KEYS & set(o)):
                raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): give one region: a box (min, max), a "
                                  f"cylinder (center, axis, radius, length) or a label; got keys {sorted(o)}")
            if shapes[2] and not isinstance(o["label"], int):
                raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): label = {o['label']!r} must be an integer")
            if shapes[0]:
                lo, hi = np.asarray(o["min"], float), np.asarray(o["max"], float)
                if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
                    raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): min {o['min']} must be below max {o['max']}")
            elif shapes[1]:
                c, ax = np.asarray(o["center"], float), np.asarray(o["axis"], float)
                if c.shape != (3,) or ax.shape != (3,) or not np.linalg.norm(ax) > 0:
                    raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): center and axis must be [x, y, z], "
                                      f"the axis non-zero (got {o['center']}, {o['axis']})")
                if not (float(o["radius"]) > 0 and float(o["length"]) > 0):
                    raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): radius {o['radius']} and length "
                                      f"{o['length']} must be > 0")


def require_surface(p: PointCloudSceneParams, where: str) -> None:
    """At least one object is a surface to clean (checked before a run, not on the config file)."""
    if not p.rest_surfaces and not any(o.get("role") == "surface" for o in p.objects):
        raise ConfigError(f"{where}.objects: no object has role: surface and rest_surfaces = 0; name the surfaces "
                          f"to clean by box (e.g. {{name: blade, role: surface, min: [x, y, z], max: [x, y, z]}}) "
                          f"or make the largest clusters of the rest surfaces (rest_surfaces: N)")


def read_cloud(path: str, units_scale: float) -> Any:
    """The cloud as an Open3D PointCloud (InputError naming the file when unreadable or empty)."""
    import open3d as o3d

    p = Path(path).expanduser()
    if not str(path):
        raise InputError("scene/point_cloud.path is empty: name the point cloud file")
    if not p.is_file():
        raise InputError(f"point cloud {str(p)!r} does not exist: set scene.path to your cloud (the default scene's "
                         f"simulated scan is written by python -m propcover.plugins.scene.simulated_scan --out {path})")
    fmt = {".xyz": "xyz", ".xyzn": "xyzn", ".pts": "pts", ".ply": "ply", ".pcd": "pcd", ".txt": "xyz"}.get(p.suffix.lower())
    if fmt is None:
        raise InputError(f"point cloud {str(p)!r}: unknown format {p.suffix!r} (use .ply, .pcd, .xyz, .xyzn, .pts)")
    pcd = o3d.io.read_point_cloud(str(p), format=fmt)
    if len(pcd.points) == 0:
        raise InputError(f"point cloud {str(p)!r} has no points (or is not a {fmt} file)")
    P = np.asarray(pcd.points)
    if not np.all(np.isfinite(P)):
        raise InputError(f"point cloud {str(p)!r} has non-finite coordinates")
    if units_scale != 1.0:
        pcd.scale(units_scale, center=np.zeros(3))
    return pcd


def read_labels(path: str, field: str) -> np.ndarray:
    """The per-point integer labels of a cloud file (its ``field`` attribute; text: the last
    column), in the file's point order; InputError naming what the file has otherwise."""
    import open3d as o3d

    p = Path(path).expanduser()
    if p.suffix.lower() in (".ply", ".pcd"):
        t = o3d.t.io.read_point_cloud(str(p))
        if field not in t.point:
            raise InputError(f"point cloud {str(p)!r} has no per-point {field!r} attribute for the objects' labels "
                             f"(it has {sorted(k for k in t.point if k != 'positions')}); set scene.label_field")
        return np.asarray(t.point[field].numpy()).reshape(-1).astype(np.int64)
    try:
        A = np.loadtxt(p, ndmin=2, comments="#")
    except ValueError as exc:
        raise InputError(f"point cloud {str(p)!r}: cannot read a label column ({exc})") from None
    if A.shape[1] not in (4, 7):
        raise InputError(f"point cloud {str(p)!r}: objects use labels, so its rows must be x y z label or x y z nx ny "
                         f"nz label; they have {A.shape[1]} columns")
    if not np.all(A[:, -1] == np.round(A[:, -1])):
        raise InputError(f"point cloud {str(p)!r}: the label column (the last) holds non-integers")
    return A[:, -1].astype(np.int64)


def ransac_plane(P: np.ndarray, dist_m: float, iterations: int = 500, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(unit normal n, offset d) of the plane n·x = d with the most points within ``dist_m``,
    refined by least squares on them; and the inlier mask. Seeded and single-threaded (Open3D's
    segment_plane runs its trials in parallel), so the same points give the same plane."""
    rng = np.random.default_rng(seed)
    tri = P[rng.integers(0, len(P), size=(iterations, 3))]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ok = np.linalg.norm(n, axis=1) > 1e-12
    n, tri = n[ok] / np.linalg.norm(n[ok], axis=1, keepdims=True), tri[ok]
    d = np.einsum("ij,ij->i", n, tri[:, 0])
    best, best_count = 0, -1
    for k in range(0, len(n), 64):  # inlier counts in blocks: (64, N) at a time
        counts = (np.abs(P @ n[k:k + 64].T - d[k:k + 64]) <= dist_m).sum(axis=0)
        if counts.max() > best_count:
            best, best_count = k + int(np.argmax(counts)), int(counts.max())
    inl = np.abs(P @ n[best] - d[best]) <= dist_m
    c = P[inl].mean(axis=0)
    normal = np.linalg.svd(P[inl] - c, full_matrices=False)[2][2]
    inl = np.abs((P - c) @ normal) <= dist_m
    return np.r_[normal, normal @ c], inl


def median_spacing(P: np.ndarray) -> float:
    """Median distance of a point to its nearest neighbour [m]."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(P).query(P, k=2)
    return float(np.median(d[:, 1]))


def clean_cloud(pcd: Any, p: PointCloudSceneParams) -> tuple[Any, dict]:
    """Downsampled, outliers removed, with normals; and counts for the notes."""
    import open3d as o3d

    stats = {"read": len(pcd.points)}
    if p.voxel_m > 0:
        pcd = pcd.voxel_down_sample(p.voxel_m)
    stats["downsampled"] = len(pcd.points)
    if p.outlier_neighbours > 0 and len(pcd.points) > p.outlier_neighbours:
        pcd, _ = pcd.remove_statistical_outlier(p.outlier_neighbours, p.outlier_std)
    stats["kept"] = len(pcd.points)
    h = median_spacing(np.asarray(pcd.points))
    stats["spacing_m"] = h
    stats["normals_given"] = bool(pcd.has_normals())
    if not pcd.has_normals():
        radius = p.normal_radius_m or 3.0 * h
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=30))
    return pcd, stats


def _oriented(pcd: Any, toward: Any) -> Any:
    """A copy with the normals flipped to face ``toward`` (a point), or away from the centroid."""
    import open3d as o3d

    P, N = np.asarray(pcd.points), np.asarray(pcd.normals)
    ref = np.asarray(toward, float) - P if toward is not None else P - P.mean(axis=0)
    out = o3d.geometry.PointCloud(pcd)
    out.normals = o3d.utility.Vector3dVector(np.where((np.einsum("ij,ij->i", N, ref) < 0)[:, None], -N, N))
    return out


def _oriented_across(pcd: Any, radius_m: float) -> Any:
    """A copy with each normal pointing away from the centroid of the points within
    ``radius_m`` (a thin body's points on both faces: the normal points out of the body)."""
    import open3d as o3d
    from scipy.spatial import cKDTree

    P, N = np.asarray(pcd.points), np.asarray(pcd.normals)
    tree = cKDTree(P)
    c = np.array([P[idx].mean(axis=0) for idx in tree.query_ball_point(P, radius_m)])
    out = o3d.geometry.PointCloud(pcd)
    out.normals = o3d.utility.Vector3dVector(np.where((np.einsum("ij,ij->i", N, P - c) < 0)[:, None], -N, N))
    return out


def _compact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V, F) without the vertices no triangle uses, F renumbered."""
    used = np.unique(F)
    remap = np.full(len(V), -1, np.int64)
    remap[used] = np.arange(len(used))
    return V[used], remap[F]


def _largest_part(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The connected part of (V, F) with the most triangles, unused vertices dropped."""
    if not len(F):
        return V, F
    part = val.face_parts(F, len(V))
    return _compact(V, F[part == np.bincount(part).argmax()])


def plane_smoothed(P: np.ndarray, k: int) -> np.ndarray:
    """Each point projected onto the least-squares plane of its k nearest neighbours (itself
    included): scan noise across the surface removed, the points' spread along it kept."""
    from scipy.spatial import cKDTree

    if k < 3 or len(P) <= k:
        return P
    _, idx = cKDTree(P).query(P, k=k)
    Q = P[idx]  # (N, k, 3)
    c = Q.mean(axis=1)
    _, _, vt = np.linalg.svd(Q - c[:, None], full_matrices=False)
    n = vt[:, 2]  # the direction of least spread
    return P - np.einsum("ij,ij->i", P - c, n)[:, None] * n


def heightfield_mesh(P: np.ndarray, max_edge_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Delaunay triangles of the points projected onto their best-fit plane, without triangles
    that have an edge longer than ``max_edge_m`` (gaps and the hull's long chords): a sheet that
    is a height field over that plane gets no folds, whatever the scan's noise along it."""
    from scipy.spatial import Delaunay

    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    uv = (P - c) @ vt[:2].T
    F = np.asarray(Delaunay(uv).simplices, dtype=np.int64)
    e = np.stack([np.linalg.norm(P[F[:, i]] - P[F[:, (i + 1) % 3]], axis=1) for i in range(3)], axis=1)
    return _compact(P, F[e.max(axis=1) <= max_edge_m])


def reconstruct_sheet(pcd: Any, h: float, p: PointCloudSceneParams, name: str) -> tuple[np.ndarray, np.ndarray]:
    """An open sheet through the points (plane-smoothed; height field or ball pivoting), its
    largest part, its triangles facing the points' normals."""
    import open3d as o3d

    if p.smooth_neighbours:
        pcd = o3d.geometry.PointCloud(pcd)
        pcd.points = o3d.utility.Vector3dVector(plane_smoothed(np.asarray(pcd.points), p.smooth_neighbours))
    if p.surface_spacing_factor > 1.0:
        pcd = pcd.voxel_down_sample(p.surface_spacing_factor * h)
        h = p.surface_spacing_factor * h
    if p.surface_method == "heightfield":
        V, F = heightfield_mesh(np.asarray(pcd.points, float), p.max_edge_factor * h)
    else:
        radii = o3d.utility.DoubleVector([f * h for f in p.bpa_radius_factors])
        mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pcd, radii)
        mesh.remove_duplicated_triangles()
        mesh.remove_degenerate_triangles()
        mesh.remove_non_manifold_edges()
        mesh.remove_unreferenced_vertices()
        V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.triangles, np.int64)
    if len(F) == 0:
        knob = (f"scene.max_edge_factor (now {p.max_edge_factor} × {h:.4f} m)" if p.surface_method == "heightfield"
                else f"scene.bpa_radius_factors (now {p.bpa_radius_factors} × {h:.4f} m)")
        raise InputError(f"point cloud object {name!r}: {p.surface_method} made no triangles from {len(pcd.points)} "
                         f"points; raise {knob}")
    V, F = _largest_part(V, F)
    # face the side the points' normals give (the side to clean), by majority
    N = np.asarray(pcd.normals)
    from scipy.spatial import cKDTree

    _, idx = cKDTree(np.asarray(pcd.points)).query(V[F].mean(axis=1))
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    if np.count_nonzero(np.einsum("ij,ij->i", fn, N[idx]) < 0) > len(F) / 2:  # one flip for the whole sheet: the
        F = F[:, ::-1]  # triangulation is consistently oriented, single noisy normals must not fold it
    return V, F


def edge_chain(V: np.ndarray, F: np.ndarray, near_root: Any, name: str) -> np.ndarray:
    """The part of a face's outer boundary that is not its root: vertex ids in the boundary's
    direction (the triangles' half-edges), from one end of the root to the other.
    ``near_root(points) -> mask`` says which boundary vertices touch another object."""
    loop = max(val.boundary_loops(F), key=lambda lp: val.loop_length(V, lp))
    root = near_root(V[loop])
    if root.all() or not root.any():
        raise InputError(f"point cloud object {name!r} (two-sided): {'all' if root.any() else 'none'} of a face's "
                         f"boundary touches another object; a two-sided surface is open where it meets one (its "
                         f"root): check the regions of the objects it stands on, or raise scene.root_gap_m")
    # the longest cyclic run of root vertices is the root; the rest is the edge
    starts = np.flatnonzero(root & ~np.roll(root, 1))
    ends = np.flatnonzero(root & ~np.roll(root, -1))
    lengths = [(e - b) % len(loop) + 1 for b, e in zip(starts, ends[np.searchsorted(ends, starts) % len(ends)])]
    k = int(np.argmax(lengths))
    first_edge = (starts[k] + lengths[k]) % len(loop)
    loop = np.roll(loop, -first_edge)
    return loop[: len(loop) - lengths[k]]


def zip_faces(VA: np.ndarray, FA: np.ndarray, VB: np.ndarray, FB: np.ndarray, near_root: Any,
              name: str) -> tuple[np.ndarray, np.ndarray]:
    """Faces A and B joined by a strip of triangles between their edge chains (each step
    takes the shorter new diagonal), oriented with both faces; A's vertices first."""
    a = edge_chain(VA, FA, near_root, name)
    b = edge_chain(VB, FB, near_root, name)[::-1]  # consistently oriented faces run their common edge oppositely
    if (np.linalg.norm(VA[a[0]] - VB[b[0]]) + np.linalg.norm(VA[a[-1]] - VB[b[-1]])
            > np.linalg.norm(VA[a[0]] - VB[b[-1]]) + np.linalg.norm(VA[a[-1]] - VB[b[0]])):
        raise InputError(f"point cloud object {name!r} (two-sided): its faces do not meet end to end along their "
                         f"edges (are the scanner's normals pointing out of the body?)")
    off, i, j, strip = len(VA), 0, 0, []
    while i < len(a) - 1 or j < len(b) - 1:
        if j == len(b) - 1 or (i < len(a) - 1 and np.linalg.norm(VA[a[i + 1]] - VB[b[j]])
                               <= np.linalg.norm(VA[a[i]] - VB[b[j + 1]])):
            strip.append((a[i + 1], a[i], b[j] + off))
            i += 1
        else:
            strip.append((b[j] + off, b[j + 1] + off, a[i]))
            j += 1
    return np.vstack([VA, VB]), np.vstack([FA, FB + off, np.asarray(strip, np.int64).reshape(-1, 3)])


def reconstruct_two_sided(pcd: Any, h: float, p: PointCloudSceneParams, name: str, near_root: Any,
                          max_rounds: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Both faces of a thin body as one sheet, open at its root (module docstring): the points
    split by their normals' sign along the thinnest axis, one sheet per face, triangles where
    the faces cross dropped (they overlap at edges thinner than the noise) until the zipped
    sheet crosses nowhere."""
    P, N = np.asarray(pcd.points), np.asarray(pcd.normals)
    _, _, vt = np.linalg.svd(P - P.mean(axis=0), full_matrices=False)
    front = N @ vt[2] >= 0
    faces = []
    for side in (front, ~front):
        if np.count_nonzero(side) < 10:
            raise InputError(f"point cloud object {name!r} (two-sided): one face has {np.count_nonzero(side)} "
                             f"points; is it one-sided (sides: 1)?")
        V, F = reconstruct_sheet(pcd.select_by_index(np.flatnonzero(side).tolist()), h, p, name)
        faces.append(val.merge_duplicates(V, F)[:2])  # one vertex per corner: its boundary loops are walked
    (VA, FA), (VB, FB) = faces
    for _ in range(max_rounds):
        V, F = zip_faces(VA, FA, VB, FB, near_root, name)
        crossing = val.self_intersections(V, F)
        if not len(crossing):
            return V, F
        bad = np.unique(crossing.ravel())
        nA, nB = len(FA), len(FB)
        strip_vertices = np.unique(F[bad[bad >= nA + nB]])  # a crossing strip triangle: drop the face ones at its corners
        dropA = np.isin(np.arange(nA), bad) | np.isin(FA, strip_vertices[strip_vertices < len(VA)]).any(axis=1)
        dropB = (np.isin(np.arange(nB), bad - nA)
                 | np.isin(FB, strip_vertices[strip_vertices >= len(VA)] - len(VA)).any(axis=1))
        VA, FA = _largest_part(*_compact(VA, FA[~dropA]))
        VB, FB = _largest_part(*_compact(VB, FB[~dropB]))
    raise InputError(f"point cloud object {name!r} (two-sided): its faces still cross after {max_rounds} rounds of "
                     f"trimming ({len(crossing)} crossing pairs); smooth more (scene.smooth_neighbours) or "
                     f"thin the faces more (scene.surface_spacing_factor)")


def reconstruct_obstacle(pcd: Any, p: PointCloudSceneParams, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A closed mesh around the object's points (screened Poisson, single-threaded), trimmed."""
    import open3d as o3d

    mesh, density = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(pcd, depth=p.poisson_depth, n_threads=1)
    d = np.asarray(density)
    if p.poisson_trim_quantile > 0 and len(d):
        mesh.remove_vertices_by_mask(d < np.quantile(d, p.poisson_trim_quantile))
    mesh.remove_degenerate_triangles()
    mesh.remove_unreferenced_vertices()
    V, F = np.asarray(mesh.vertices, float), np.asarray(mesh.triangles, np.int64)
    if len(F) == 0:
        raise InputError(f"point cloud object {name!r}: Poisson reconstruction made no triangles from "
                         f"{len(pcd.points)} points")
    return _largest_part(V, F)


def region_mask(o: dict, P: np.ndarray, labels: np.ndarray | None = None) -> np.ndarray:
    """Which points lie in an object's region (a box, a cylinder centred on ``center``, or a label)."""
    if "label" in o:
        return labels == int(o["label"])
    if "radius" in o:
        c, ax = np.asarray(o["center"], float), np.asarray(o["axis"], float)
        ax = ax / np.linalg.norm(ax)
        along = (P - c) @ ax
        across = np.linalg.norm(P - c - along[:, None] * ax, axis=1)
        return (np.abs(along) <= 0.5 * float(o["length"])) & (across <= float(o["radius"]))
    lo, hi = np.asarray(o["min"], float), np.asarray(o["max"], float)
    return np.all((P >= lo) & (P <= hi), axis=1)


def _describe(o: dict) -> str:
    if "label" in o:
        return f"label {o['label']}"
    return (f"cylinder (centre {o['center']}, axis {o['axis']}, radius {o['radius']}, length {o['length']})"
            if "radius" in o else f"box {o['min']} .. {o['max']}")


def segment(pcd: Any, h: float, p: PointCloudSceneParams,
            labels: np.ndarray | None = None) -> list[tuple[dict, np.ndarray]]:
    """(object spec, point indices) per object: the regions first, then the RANSAC planes of
    the rest (role "plane"), then DBSCAN clusters of what is left (the ``rest_surfaces``
    largest are surfaces)."""
    P = np.asarray(pcd.points)
    free = np.ones(len(P), dtype=bool)
    out = []
    for o in p.objects:
        idx = np.flatnonzero(free & region_mask(o, P, labels))
        if len(idx) < 10:
            raise InputError(f"point cloud object {o['name']!r}: its {_describe(o)} holds {len(idx)} points (after "
                             f"outlier removal and the regions before it); check the region and units_scale")
        free[idx] = False
        out.append((o, idx))
    for k in range(p.planes):
        rest = np.flatnonzero(free)
        if len(rest) < p.plane_min_points:
            break
        _, inl = ransac_plane(P[rest], p.plane_distance_m or 2.0 * h, seed=k)
        if inl.sum() < p.plane_min_points:
            break
        free[rest[inl]] = False
        if p.plane_role == "obstacle":
            out.append(({"name": f"plane_{k}", "role": "plane"}, rest[inl]))
    rest = np.flatnonzero(free)
    if (p.rest == "obstacles" or p.rest_surfaces) and len(rest) >= p.dbscan_min_points:
        sub = pcd.select_by_index(rest.tolist())
        cluster = np.asarray(sub.cluster_dbscan(eps=p.dbscan_eps_m or 3.0 * h, min_points=p.dbscan_core_points))
        sizes = np.bincount(cluster[cluster >= 0]) if (cluster >= 0).any() else np.zeros(0, np.int64)
        order = [k for k in np.argsort(-sizes, kind="stable") if sizes[k] >= p.dbscan_min_points]  # largest first
        for rank, k in enumerate(order):
            if rank < p.rest_surfaces:
                out.append(({"name": f"surface_{rank}", "role": "surface"}, rest[cluster == k]))
            elif p.rest == "obstacles":
                out.append(({"name": f"object_{rank - p.rest_surfaces}", "role": "obstacle"}, rest[cluster == k]))
        if len(order) < p.rest_surfaces:
            raise InputError(f"scene.rest_surfaces = {p.rest_surfaces}, but the points in no region make "
                             f"{len(order)} DBSCAN cluster(s) of at least {p.dbscan_min_points} points")
    elif p.rest_surfaces:
        raise InputError(f"scene.rest_surfaces = {p.rest_surfaces}, but only {len(rest)} points are in no region")
    return out


def load_point_cloud_scene(p: PointCloudSceneParams, where: str = "scene/point_cloud"
                           ) -> tuple[SurfaceSet, ObstacleSet, list[str]]:
    """Read, clean, segment and reconstruct; (surfaces, obstacles, notes)."""
    from scipy.spatial import cKDTree

    p.validate(where)
    require_surface(p, where)
    raw = read_cloud(p.path, p.units_scale)
    labels = None
    if any("label" in o for o in p.objects):
        labels = read_labels(p.path, p.label_field)
        if len(labels) != len(raw.points):
            raise InputError(f"point cloud {p.path!r}: {len(labels)} labels for {len(raw.points)} points")
        tree_raw = cKDTree(np.asarray(raw.points))
    pcd, stats = clean_cloud(raw, p)
    if labels is not None:  # the cleaned points keep the label of the nearest point read
        labels = labels[tree_raw.query(np.asarray(pcd.points))[1]]
    h = stats["spacing_m"]
    notes = [f"point cloud: {stats['read']} points read, {stats['downsampled']} after downsampling, {stats['kept']} "
             f"after outlier removal; median spacing {1000 * h:.1f} mm"]
    surfaces = {"names": [], "vertices": [], "faces": [], "root_vertices": []}
    obstacles = {"names": [], "vertices": [], "faces": []}
    parts = segment(pcd, h, p, labels)
    P = np.asarray(pcd.points)
    for k, (spec, idx) in enumerate(parts):
        name = str(spec["name"])
        sides = int(spec.get("sides", p.sides))
        if spec["role"] == "surface" and sides == 2:
            sub = pcd.select_by_index(idx.tolist())
            if spec.get("toward") is not None:
                sub = _oriented(sub, spec["toward"])
            elif not stats["normals_given"]:  # the scanner's normals, when given, already point out of the body
                sub = _oriented_across(sub, p.two_sided_radius_m)
            others = np.concatenate([i for j, (_, i) in enumerate(parts) if j != k] or [np.zeros(0, np.int64)])
            if not len(others):
                raise InputError(f"point cloud object {name!r} (two-sided): no other object for its root to stand on")
            tree, gap = cKDTree(P[others]), p.root_gap_m or 3.0 * h
            V, F = reconstruct_two_sided(sub, h, p, name, lambda Q: tree.query(Q)[0] <= gap)
        elif spec["role"] == "plane":  # an open sheet: a thin-shell obstacle
            sub = pcd.select_by_index(idx.tolist()).voxel_down_sample(p.surface_spacing_factor * h)
            V, F = _largest_part(*heightfield_mesh(np.asarray(sub.points, float),
                                                   p.max_edge_factor * p.surface_spacing_factor * h))
        elif spec["role"] == "surface":
            V, F = reconstruct_sheet(_oriented(pcd.select_by_index(idx.tolist()), spec.get("toward")), h, p, name)
        else:
            V, F = reconstruct_obstacle(_oriented(pcd.select_by_index(idx.tolist()), spec.get("toward")), p, name)
        if spec["role"] == "surface":
            label = f"surface {name!r} (reconstructed from {len(idx)} points)"
            V, F, old_to_new = val.merge_duplicates(V, F)
            notes += val.check_surface(V, F, label)
            R = val.root_vertices(V, F, spec.get("root", p.root), label, old_to_new)
            for key, v in (("names", name), ("vertices", V), ("faces", F), ("root_vertices", R.astype(np.int64))):
                surfaces[key].append(v)
            area = float(val.triangle_areas(V, F).sum())
            notes.append(f"{name}: {'two-sided ' if sides == 2 else ''}surface of {len(F)} triangles, {area:.4f} m² "
                         f"from {len(idx)} points")
        else:
            F, warn = val.check_obstacle(V, F, f"obstacle {name!r} (reconstructed from {len(idx)} points)")
            notes += warn
            for key, v in (("names", name), ("vertices", V), ("faces", F)):
                obstacles[key].append(v)
            notes.append(f"{name}: obstacle of {len(F)} triangles from {len(idx)} points")
    return (SurfaceSet(**surfaces),
            ObstacleSet(**obstacles, no_go=val.check_no_go(p.no_go, f"{where}.no_go")), notes)


@register
class PointCloudScene(Stage):
    """The workspace from a point cloud: cleaned, segmented into objects, reconstructed (Open3D)."""

    family = "scene"
    name = "point_cloud"
    version = "1"
    Params = PointCloudSceneParams
    inputs: dict[str, type] = {}
    outputs = {"surfaces": SurfaceSet, "obstacles": ObstacleSet}
    description = "surfaces and obstacles reconstructed from a scanned point cloud (Open3D)"

    def input_files(self) -> list[Path]:
        """The cloud's content is part of the cache key."""
        return [Path(self.params.path)] if self.params.path else []

    def validate(self) -> None:
        """The params and the file's readability, before any node runs (the reconstruction is the run)."""
        self.params.validate("scene/point_cloud")
        require_surface(self.params, "scene/point_cloud")
        read_cloud(self.params.path, self.params.units_scale)

    def run(self, inputs: dict[str, Any], ctx: Any) -> dict[str, Any]:
        surfaces, obstacles, notes = load_point_cloud_scene(self.params)
        for msg in notes:
            ctx.note(msg)
        return {"surfaces": surfaces, "obstacles": obstacles}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        log_scene(outputs["surfaces"], outputs["obstacles"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        return export_scene(outputs["surfaces"], outputs["obstacles"], folder)
