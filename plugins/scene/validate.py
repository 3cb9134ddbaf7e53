"""Checks of user meshes and scene data, shared by every scene plugin.

Each check raises :class:`InputError` (or :class:`ConfigError` for a bad config value)
with one message naming the file (or mesh) and the problem, or returns warnings as
strings for the stage to pass to ``ctx.note``. Policy (errors vs warnings):

| check                                   | surface to clean | obstacle  |
|-----------------------------------------|------------------|-----------|
| missing / unreadable / unsupported file | error            | error     |
| no vertices or no triangles             | error            | error     |
| NaN or infinite vertex coordinates      | error            | error     |
| zero-area (degenerate) triangles        | error (¹)        | warning, dropped |
| non-manifold edges (> 2 triangles)      | error (²)        | warning   |
| several separate parts in one mesh      | error (⁴)        | fine      |
| self-intersecting (triangles cross)     | error (⁴)        | fine      |
| not watertight (open boundary)          | fine (a blade is open at its root) | warning (³) |
| bounding box > 50 m or < 1 cm           | warning          | warning   |
| no root curve (closed surface, bad ids) | error            | –         |

(¹) the heat method's cotangent Laplacian is undefined on zero-area triangles.
(²) geodesic distances and isolines need a manifold surface.
(³) a signed distance needs a closed mesh: inside/outside may be wrong near the holes.
(⁴) a surface to clean is one sheet: isolines of a file holding two crossing blade copies
    join the copies and leave one of them effectively unsampled. propcover refuses such a
    file rather than splitting it (which part is which blade, and which root curve is whose,
    only the user knows): give each part its own file, one entry of ``surfaces`` each.
    Coplanar overlapping triangles are not detected (they cross nowhere).
"""
from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError, InputError

MESH_SUFFIXES = (".stl", ".obj", ".ply")
MAX_EXTENT_M = 50.0
MIN_EXTENT_M = 0.01
AREA_EPS_REL = 1e-14  # a triangle is degenerate below this area relative to the bbox diagonal²


# ------------------------------------------------------------------------------- loading
def load_mesh_file(path: str | Path, units_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Read an STL/OBJ/PLY triangle mesh as (V float64 (N,3) [m], F int64 (M,3)).

    Vertices are scaled by ``units_scale`` and exact duplicates merged (STL stores every
    triangle's corners separately) keeping first-occurrence order, so the vertex ids of
    an OBJ/PLY file without duplicates are kept. Raises InputError naming the file.
    """
    V, F, _ = load_mesh_file_with_map(path, units_scale)
    return V, F


def load_mesh_file_with_map(path: str | Path, units_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """As :func:`load_mesh_file`, also returning the file-vertex → merged-vertex id map."""
    import trimesh

    p = Path(path)
    if p.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"{p}: unsupported mesh format {p.suffix!r}; use one of {list(MESH_SUFFIXES)}")
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    if p.stat().st_size == 0:
        raise InputError(f"{p}: the file is empty")
    try:
        loaded = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:  # noqa: BLE001 - any parser failure is the user's file
        raise InputError(f"{p}: cannot read the mesh ({type(exc).__name__}: {exc})") from None
    V = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    F = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(V) == 0 or len(F) == 0:
        raise InputError(f"{p}: no triangles in the file ({len(V)} vertices, {len(F)} triangles); "
                         "is it a triangle mesh in STL/OBJ/PLY format?")
    check_finite(V, str(p))
    if F.min() < 0 or F.max() >= len(V):
        raise InputError(f"{p}: triangle vertex ids out of range 0…{len(V) - 1}")
    V = V * float(units_scale)
    return merge_duplicates(V, F)


def merge_duplicates(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge bit-identical vertices (first-occurrence order); return (V, F, old → new id)."""
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    order = np.argsort(first)  # unique rows in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    old_to_new = rank[inverse]
    return V[first[order]], old_to_new[F], old_to_new


# -------------------------------------------------------------------------------- checks
def check_finite(V: np.ndarray, label: str) -> None:
    """InputError if any vertex coordinate is NaN or infinite."""
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{label}: NaN or infinite vertex coordinates in {int(bad.sum())} vertex(es), "
                         f"first: vertex {i} = {V[i].tolist()}")


def triangle_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def degenerate_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Mask of zero-area triangles (repeated corners or collinear, to round-off)."""
    diag2 = float(np.sum((V.max(0) - V.min(0)) ** 2)) if len(V) else 0.0
    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
    return repeated | (triangle_areas(V, F) <= AREA_EPS_REL * max(diag2, 1e-300))


def edge_use(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2) and how many triangles use each."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0, return_counts=True)


def scale_warning(V: np.ndarray, label: str) -> str | None:
    """A warning if the bounding box is absurd for a propeller scene in metres."""
    ext = V.max(0) - V.min(0)
    big = float(ext.max())
    box = f"bounding box {np.round(V.min(0), 4).tolist()} … {np.round(V.max(0), 4).tolist()} m"
    if big > MAX_EXTENT_M:
        return (f"{label}: {box} is larger than {MAX_EXTENT_M:g} m: is the file in millimetres? "
                f"set units_scale: 0.001")
    if big < MIN_EXTENT_M:
        return (f"{label}: {box} is smaller than {MIN_EXTENT_M * 100:g} cm: check the units "
                f"(units_scale multiplies the file's coordinates into metres)")
    return None


def check_surface(V: np.ndarray, F: np.ndarray, label: str) -> list[str]:
    """Checks of a surface to clean; raises on what breaks geodesics, returns warnings."""
    check_finite(V, label)
    deg = degenerate_faces(V, F)
    if deg.any():
        i = int(np.flatnonzero(deg)[0])
        raise InputError(f"{label}: {int(deg.sum())} degenerate (zero-area) triangles, first: triangle {i} "
                         f"{F[i].tolist()}; the geodesic (heat) method needs non-degenerate triangles: "
                         "clean the mesh (e.g. merge vertices, remove zero-area faces)")
    edges, count = edge_use(F)
    nm = count > 2
    if nm.any():
        raise InputError(f"{label}: {int(nm.sum())} non-manifold edges (used by more than two triangles), "
                         f"first: vertices {edges[nm][0].tolist()}; a surface to clean must be a manifold")
    check_sheet(V, F, label)
    warn = scale_warning(V, label)
    return [warn] if warn else []


def face_parts(F: np.ndarray, n_vertices: int) -> np.ndarray:
    """The connected part (through shared vertices) of every triangle: labels (F,)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    a = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    b = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n_vertices, n_vertices))
    _, label = connected_components(graph, directed=False)
    return label[F[:, 0]]


def mesh_parts(F: np.ndarray, n_vertices: int) -> np.ndarray:
    """Triangle counts of the connected parts (through shared vertices), largest first."""
    return np.sort(np.bincount(face_parts(F, n_vertices)))[::-1]


def _segment_crosses(P0: np.ndarray, P1: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray,
                     eps: float = 1e-9) -> np.ndarray:
    """Mask: segment P0→P1 meets triangle ABC (its inside or its edges) strictly between the
    segment's ends (Möller–Trumbore, batched; a segment parallel to the plane does not).
    Edges meeting edges count: two copies of a grid crossing at 90° cross exactly there."""
    d = P1 - P0
    e1, e2 = B - A, C - A
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) * np.linalg.norm(d, axis=1)
    ok = np.abs(det) > 1e-12 * scale
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = P0 - A
    u = np.einsum("ij,ij->i", s, h) * inv
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", d, q) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > eps) & (t < 1 - eps)


_CROSSINGS: dict[str, np.ndarray] = {}  # mesh digest -> crossing pairs (validation pass, then run)


def self_intersections(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(K, 2) pairs of triangles that cross each other (sharing an edge never counts, sharing
    a corner only if they also cross elsewhere), ids in ``F``.

    Open3D's ``is_self_intersecting`` tests all n² pairs (2 s for 20k triangles on a busy
    core, 30 s for 120k). Here: candidate pairs from a KD-tree of triangle centres (each pair
    found from its larger triangle, within twice its circumradius), kept if their bounding
    boxes overlap and neither triangle lies strictly on one side of the other's plane; then
    each edge against the other triangle. Linear in practice (0.2 s for the 7k-triangle
    blade). It finds every pair Open3D finds, and also pairs whose edges meet exactly (a test
    checks both on crossing meshes); a clean mesh has neither.
    """
    from scipy.spatial import cKDTree

    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    memo = hashlib.sha256(V.tobytes() + F.tobytes()).hexdigest()
    if memo in _CROSSINGS:
        return _CROSSINGS[memo]
    T = V[F]
    centre = T.mean(1)
    radius = np.linalg.norm(T - centre[:, None], axis=2).max(1)
    near = cKDTree(centre).query_ball_point(centre, 2 * radius + 1e-12, return_sorted=False)
    count = np.fromiter(map(len, near), np.int64, len(near))
    i = np.repeat(np.arange(len(F)), count)
    j = np.fromiter((x for lst in near for x in lst), np.int64, int(count.sum()))
    keep = (radius[i] > radius[j]) | ((radius[i] == radius[j]) & (i < j))
    i, j = i[keep], j[keep]
    lo, hi = T.min(1), T.max(1)
    overlap = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
    i, j = i[overlap], j[overlap]
    same = F[i][:, :, None] == F[j][:, None, :]
    shared_i, shared_j = same.any(2), same.any(1)  # which corners the pair shares
    normal = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = normal / np.where(length > 0, length, 1.0)
    offset = np.einsum("ij,ij->i", normal, T[:, 0])
    size = np.linalg.norm(hi - lo, axis=1)
    tol = 1e-9 * np.maximum(size[i], size[j])[:, None]

    def one_side(X: np.ndarray, Y: np.ndarray, shared: np.ndarray) -> np.ndarray:
        dist = np.einsum("pkj,pj->pk", T[X], normal[Y]) - offset[Y][:, None]
        return ((dist > tol) | shared).all(1) | ((dist < -tol) | shared).all(1)

    apart = (shared_i.sum(1) >= 2) | one_side(j, i, shared_j) | one_side(i, j, shared_i)
    i, j, shared_i, shared_j = i[~apart], j[~apart], shared_i[~apart], shared_j[~apart]
    hit = np.zeros(len(i), bool)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        for X, Y, shared in ((i, j, shared_i), (j, i, shared_j)):
            k = np.flatnonzero(~hit & ~shared[:, a] & ~shared[:, b])  # edges with no shared end
            if len(k):
                hit[k] = _segment_crosses(T[X[k], a], T[X[k], b], T[Y[k], 0], T[Y[k], 1], T[Y[k], 2])
    pairs = np.sort(np.stack([i[hit], j[hit]], axis=1), axis=1)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    if len(_CROSSINGS) > 16:
        _CROSSINGS.clear()
    _CROSSINGS[memo] = pairs
    return pairs


def check_sheet(V: np.ndarray, F: np.ndarray, label: str) -> None:
    """InputError unless the mesh is one connected sheet that does not cross itself (⁴)."""
    parts = mesh_parts(F, len(V))
    crossing = self_intersections(V, F)
    problems = []
    if len(crossing):
        a, b = crossing[0].tolist()
        problems.append(f"intersects itself ({len(crossing)} pair(s) of triangles cross, first: triangles {a} and {b})")
    if len(parts) > 1:
        sizes = ", ".join(str(int(n)) for n in parts[:5]) + (", …" if len(parts) > 5 else "")
        problems.append(f"has {len(parts)} separate parts ({sizes} triangles)")
    if problems:
        raise InputError(f"{label}: the mesh {' and '.join(problems)}; a surface to clean must be one connected "
                         "sheet that does not cross itself: put each part in a file of its own (one entry of "
                         "`surfaces` each) and remove the crossings")


def check_obstacle(V: np.ndarray, F: np.ndarray, label: str) -> tuple[np.ndarray, list[str]]:
    """Checks of an obstacle mesh; returns (faces without degenerate ones, warnings)."""
    check_finite(V, label)
    warnings: list[str] = []
    deg = degenerate_faces(V, F)
    if deg.any():
        warnings.append(f"{label}: dropped {int(deg.sum())} degenerate (zero-area) triangles")
        F = F[~deg]
        if len(F) == 0:
            raise InputError(f"{label}: every triangle is degenerate (zero area)")
    edges, count = edge_use(F)
    if (count > 2).any():
        warnings.append(f"{label}: {int((count > 2).sum())} non-manifold edges; distances are fine, "
                        "but inside/outside (the SDF sign) may be wrong near them")
    if (count == 1).any():
        warnings.append(f"{label}: not watertight ({int((count == 1).sum())} open edges); the signed "
                        "distance treats it as a closed solid and may get the sign wrong near the holes")
    warn = scale_warning(V, label)
    if warn:
        warnings.append(warn)
    return F, warnings


# ----------------------------------------------------------------------------- root curve
def boundary_loops(F: np.ndarray) -> list[np.ndarray]:
    """Closed boundary loops of a triangle mesh as ordered vertex-id arrays."""
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    und = np.sort(directed, axis=1)
    _, inv, cnt = np.unique(und, axis=0, return_inverse=True, return_counts=True)
    bnd = directed[cnt[inv.reshape(-1)] == 1]
    nxt: dict[int, list[int]] = {}
    for a, b in bnd.tolist():
        nxt.setdefault(a, []).append(b)
    loops, seen = [], set()
    for start in list(nxt):
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen and v in nxt:
            seen.add(v)
            loop.append(v)
            v = nxt[v][0] if len(nxt[v]) == 1 else next((w for w in nxt[v] if w not in seen), nxt[v][0])
        if len(loop) >= 3:
            loops.append(np.asarray(loop, np.int64))
    return loops


def loop_length(V: np.ndarray, loop: np.ndarray) -> float:
    return float(np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1).sum())


def root_vertices(V: np.ndarray, F: np.ndarray, spec: Any, label: str,
                  old_to_new: np.ndarray | None = None) -> np.ndarray:
    """The root curve's vertex ids from a spec.

    spec: "largest" — the longest boundary loop; {"near": [x, y, z]} — the boundary loop
    with the vertex nearest that point (metres, after units_scale); {"vertex_file": path}
    — a text file of vertex ids of the mesh file (whitespace or comma separated).
    """
    if spec == "largest" or spec == "boundary":
        loops = boundary_loops(F)
        if not loops:
            raise InputError(f"{label}: no root curve found: the surface is closed (no boundary loop); "
                             "give root: {vertex_file: <ids.txt>}")
        return np.sort(max(loops, key=lambda lp: loop_length(V, lp)))
    if isinstance(spec, dict) and set(spec) == {"near"}:
        point = np.asarray(spec["near"], float)
        if point.shape != (3,) or not np.isfinite(point).all():
            raise ConfigError(f"{label}: root.near = {spec['near']!r} is not a point [x, y, z]")
        loops = boundary_loops(F)
        if not loops:
            raise InputError(f"{label}: no root curve found: the surface is closed (no boundary loop)")
        dist = [float(np.min(np.linalg.norm(V[lp] - point, axis=1))) for lp in loops]
        return np.sort(loops[int(np.argmin(dist))])
    if isinstance(spec, dict) and set(spec) == {"vertex_file"}:
        path = Path(spec["vertex_file"])
        try:
            text = path.read_text()
        except OSError as exc:
            raise InputError(f"{label}: cannot read the root vertex file {path} ({exc.strerror or exc})") from None
        try:
            ids = np.array([int(t) for t in text.replace(",", " ").split()], np.int64)
        except ValueError:
            raise InputError(f"{path}: root vertex ids must be integers") from None
        if len(ids) == 0:
            raise InputError(f"{path}: no root curve found: the vertex id file is empty")
        n_file = len(old_to_new) if old_to_new is not None else len(V)
        if ids.min() < 0 or ids.max() >= n_file:
            raise InputError(f"{path}: root vertex ids must be in 0…{n_file - 1}, got {ids.min()}…{ids.max()}")
        return np.unique(old_to_new[ids] if old_to_new is not None else ids)
    raise ConfigError(f"{label}: root = {spec!r}; use 'largest', {{near: [x, y, z]}} or {{vertex_file: <path>}}")


# ------------------------------------------------------------------------------- no-go
def check_no_go(regions: list[Any], where: str) -> list[dict[str, Any]]:
    """Validate no-go regions (box or half-space, see ObstacleSet); return them as plain floats."""
    out = []
    for i, reg in enumerate(regions):
        label = f"{where}[{i}]"
        if not isinstance(reg, dict) or reg.get("type") not in ("box", "halfspace"):
            raise ConfigError(f"{label} = {reg!r}: a no-go region is {{type: box, min, max}} or "
                              "{type: halfspace, normal, offset}")
        name = str(reg.get("name", f"no_go_{i}"))
        if reg["type"] == "box":
            extra = set(reg) - {"name", "type", "min", "max"}
            lo, hi = _vec3(reg.get("min"), f"{label}.min"), _vec3(reg.get("max"), f"{label}.max")
            if extra:
                raise ConfigError(f"{label}: unknown key(s) {sorted(extra)} for a box")
            if not np.all(np.asarray(lo) < np.asarray(hi)):
                raise ConfigError(f"{label}: box min {lo} must be below max {hi} on every axis")
            out.append({"name": name, "type": "box", "min": lo, "max": hi})
        else:
            extra = set(reg) - {"name", "type", "normal", "offset"}
            if extra:
                raise ConfigError(f"{label}: unknown key(s) {sorted(extra)} for a halfspace")
            n = _vec3(reg.get("normal"), f"{label}.normal")
            if not np.linalg.norm(n) > 0:
                raise ConfigError(f"{label}: the halfspace normal must not be zero")
            off = reg.get("offset")
            if isinstance(off, bool) or not isinstance(off, (int, float)) or not np.isfinite(off):
                raise ConfigError(f"{label}.offset = {off!r} is not a number")
            out.append({"name": name, "type": "halfspace", "normal": n, "offset": float(off)})
    return out


def _vec3(v: Any, label: str) -> list[float]:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{label} = {v!r} is not a point [x, y, z]") from None
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ConfigError(f"{label} = {v!r} is not a point [x, y, z]")
    return [float(x) for x in a]
