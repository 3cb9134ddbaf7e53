"""scene/point_cloud: the workspace from a point cloud (a laser scan), as the paper starts (Sec. II).

Open3D turns the cloud into the scene's meshes, step by step:

1. **read** (PLY, PCD, XYZ / XYZN / PTS text; ``units_scale`` into metres), optionally
   **downsample** on a voxel grid (``voxel_m``);
2. **outliers**: statistical outlier removal (a point whose mean distance to its
   ``outlier_neighbours`` nearest neighbours is more than ``outlier_std`` standard deviations
   above the cloud's is dropped);
3. **normals**: given ones are kept, else estimated from neighbours within
   ``normal_radius_m`` (default 3 × the median point spacing);
4. **segmentation** into objects: each user box of ``objects`` takes the points inside it
   (first box first) as one object, a surface to clean or an obstacle (``role``); the points
   in no box become obstacles by DBSCAN clustering (``rest: obstacles``, clusters of at
   least ``dbscan_min_points`` within ``dbscan_eps_m``; default ε = 3 × the spacing) or are
   dropped (``rest: drop``);
5. **normals oriented** per object toward the object's ``toward`` point (the side the
   scanner, and the tool, sees: a surface's triangles face it), or away from the object's
   centroid when none is given;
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

OBJECT_KEYS = {"name", "role", "min", "max", "toward", "root"}


@dataclass
class PointCloudSceneParams:
    """A scanned workspace: cloud file, cleaning, segmentation into objects, reconstruction."""

    path: str = param("", help="point cloud file (.ply, .pcd, .xyz, .xyzn, .pts) in the world frame")
    units_scale: float = param(1.0, gt=0.0, help="multiplies the file's coordinates into metres (0.001 for mm)")
    voxel_m: float = param(0.0, ge=0.0, help="voxel downsampling size [m] (0 = keep every point)")
    outlier_neighbours: int = param(20, ge=0, help="statistical outlier removal: neighbours per point (0 = off)")
    outlier_std: float = param(2.0, gt=0.0, help="statistical outlier removal: drop points this many std above")
    normal_radius_m: float = param(0.0, ge=0.0, help="normal estimation radius [m] (0 = 3 × median spacing)")
    objects: list[dict] = param([], help="objects by box: [{name, role: surface|obstacle, min: [x,y,z], max: "
                                         "[x,y,z], toward: [x,y,z] (the side to face), root (surfaces)}]")
    rest: str = param("obstacles", choices=("obstacles", "drop"),
                      help="points in no box: DBSCAN-clustered into obstacles, or dropped")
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
            if not isinstance(o, dict) or set(o) - OBJECT_KEYS or not {"name", "role", "min", "max"} <= set(o):
                raise ConfigError(f"{where}.objects[{k}] = {o!r}: needs name, role, min, max (and optionally "
                                  f"toward, root); known keys {sorted(OBJECT_KEYS)}")
            if o["role"] not in ("surface", "obstacle"):
                raise ConfigError(f"{where}.objects[{k}].role = {o['role']!r}: surface or obstacle")
            lo, hi = np.asarray(o["min"], float), np.asarray(o["max"], float)
            if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
                raise ConfigError(f"{where}.objects[{k}] ({o['name']!r}): min {o['min']} must be below max {o['max']}")


def require_surface(p: PointCloudSceneParams, where: str) -> None:
    """At least one object is a surface to clean (checked before a run, not on the config file)."""
    if not any(o.get("role") == "surface" for o in p.objects):
        raise ConfigError(f"{where}.objects: no object has role: surface; name the surfaces to clean by box "
                          f"(e.g. {{name: blade, role: surface, min: [x, y, z], max: [x, y, z]}})")


def read_cloud(path: str, units_scale: float) -> Any:
    """The cloud as an Open3D PointCloud (InputError naming the file when unreadable or empty)."""
    import open3d as o3d

    p = Path(path).expanduser()
    if not str(path):
        raise InputError("scene/point_cloud.path is empty: name the point cloud file")
    if not p.is_file():
        raise InputError(f"point cloud {str(p)!r} does not exist")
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


def reconstruct_surface(pcd: Any, h: float, p: PointCloudSceneParams, name: str) -> tuple[np.ndarray, np.ndarray]:
    """An open sheet through the object's points (plane-smoothed; height field or ball
    pivoting), its largest part, its triangles facing the points' normals."""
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


def segment(pcd: Any, h: float, p: PointCloudSceneParams) -> list[tuple[dict, np.ndarray]]:
    """(object spec, point indices) per object: the boxes first, then DBSCAN clusters of the rest."""
    P = np.asarray(pcd.points)
    free = np.ones(len(P), dtype=bool)
    out = []
    for o in p.objects:
        lo, hi = np.asarray(o["min"], float), np.asarray(o["max"], float)
        inside = free & np.all((P >= lo) & (P <= hi), axis=1)
        idx = np.flatnonzero(inside)
        if len(idx) < 10:
            raise InputError(f"point cloud object {o['name']!r}: its box {o['min']} .. {o['max']} holds {len(idx)} "
                             f"points (after outlier removal); check the box and units_scale")
        free[idx] = False
        out.append((o, idx))
    rest = np.flatnonzero(free)
    if p.rest == "obstacles" and len(rest) >= p.dbscan_min_points:
        sub = pcd.select_by_index(rest.tolist())
        labels = np.asarray(sub.cluster_dbscan(eps=p.dbscan_eps_m or 3.0 * h, min_points=p.dbscan_core_points))
        sizes = np.bincount(labels[labels >= 0]) if (labels >= 0).any() else np.zeros(0, np.int64)
        for k in np.argsort(-sizes, kind="stable"):  # largest first, stable names
            if sizes[k] < p.dbscan_min_points:
                break
            out.append(({"name": f"object_{len(out) - len(p.objects)}", "role": "obstacle"}, rest[labels == k]))
    return out


def load_point_cloud_scene(p: PointCloudSceneParams, where: str = "scene/point_cloud"
                           ) -> tuple[SurfaceSet, ObstacleSet, list[str]]:
    """Read, clean, segment and reconstruct; (surfaces, obstacles, notes)."""
    p.validate(where)
    require_surface(p, where)
    pcd, stats = clean_cloud(read_cloud(p.path, p.units_scale), p)
    h = stats["spacing_m"]
    notes = [f"point cloud: {stats['read']} points read, {stats['downsampled']} after downsampling, {stats['kept']} "
             f"after outlier removal; median spacing {1000 * h:.1f} mm"]
    surfaces = {"names": [], "vertices": [], "faces": [], "root_vertices": []}
    obstacles = {"names": [], "vertices": [], "faces": []}
    for spec, idx in segment(pcd, h, p):
        sub = _oriented(pcd.select_by_index(idx.tolist()), spec.get("toward"))
        name = str(spec["name"])
        if spec["role"] == "surface":
            V, F = reconstruct_surface(sub, h, p, name)
            label = f"surface {name!r} (reconstructed from {len(idx)} points)"
            V, F, old_to_new = val.merge_duplicates(V, F)
            notes += val.check_surface(V, F, label)
            R = val.root_vertices(V, F, spec.get("root", p.root), label, old_to_new)
            for k, v in (("names", name), ("vertices", V), ("faces", F), ("root_vertices", R.astype(np.int64))):
                surfaces[k].append(v)
            area = float(val.triangle_areas(V, F).sum())
            notes.append(f"{name}: surface of {len(F)} triangles, {area:.4f} m² from {len(idx)} points")
        else:
            V, F = reconstruct_obstacle(sub, p, name)
            F, warn = val.check_obstacle(V, F, f"obstacle {name!r} (reconstructed from {len(idx)} points)")
            notes += warn
            for k, v in (("names", name), ("vertices", V), ("faces", F)):
                obstacles[k].append(v)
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
