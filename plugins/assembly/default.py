"""assembly/default: the C-space path Ξ from the LL-GTSP tour and the stored sub-paths (paper III-D end).

The LL tour is an open path (the backends drop the dummy node and start right after it).
Each tour edge u → v becomes a piece:
    E  the straight segment [ξ_u, ξ_v]                       contact
    F  the stored piecewise-linear f_S path                   contact
    T  its chain of E and F edges (surface transit)           contact
    G  the stored RRT-Connect path                            lift-off
    H  a new lift-off planner call (only edges the tour uses) lift-off
Consecutive pieces of one kind merge into one segment; a contact segment and the next
lift-off share their joint configuration (stored in both, as CSpacePath requires). A
sample reached only by lift-offs (an isolated LL node: between two lift-offs, or at an
end of the open tour, where the optimal open tour puts such nodes) becomes a contact
segment of that one configuration, so the path never starts or ends with a lift-off
and the robot stops at every covered point with the tool on the surface.

Every lift-off piece the tour uses (G and H) is then refined (ours; ``liftoff_restarts: 0``
and ``shorten: {attempts: 0}`` give the paper's RRT-Connect paths as they are): the planner
is run again from its two ends with ``liftoff_restarts`` other seeds, the stored path and
each new one are shortened by partial shortcuts on tool travel (``motion.shorten``), and
the cheapest is kept. Every kept path passed ``motion_valid`` segment by segment.

Planner failures on H edges are retried with other seeds (``retries``). If an edge still
fails, the tour is cut there and the path is the longest connected run of the tour (most
covered points); the dropped points are reported. Only if not even that exists (no run
with two configurations) does the stage raise ``AssemblyError``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import PropcoverError
from propcover.core.params import component, param
from propcover.core.registry import register
from propcover.core.stage import Stage
from propcover.plugins.assembly.artifacts import CSpacePath
from propcover.plugins.assembly.refine import refine_liftoffs
from propcover.plugins.assembly.toolpath import ToolPath
from propcover.plugins.collision.artifacts import CollisionModel
from propcover.motion.classes import LIFTOFF, LINEAR, LL_NAMES, NONE, PIECEWISE, TRANSIT, counts_text, transit_chain
from propcover.motion.parallel import pair_seed, plan_liftoffs_retrying
from propcover.plugins.gtsp.artifacts import GTSPTour
from propcover.plugins.ik.artifacts import IKFamilies
from propcover.plugins.ll_graph.artifacts import LLGraph
from propcover.plugins.sampler.artifacts import Samples
from propcover.plugins.robot.artifacts import RobotSpec


class AssemblyError(PropcoverError):
    """No C-space path can be assembled from the tour."""


@dataclass
class AssemblyParams:
    planner: Any = component("liftoff", "ompl_rrt_connect", help="the lift-off planner for H edges the tour uses "
                                                                  "(config: ${liftoff})")
    seed: int = param(0, ge=0, help="base seed of the H-edge planner calls")
    retries: int = param(2, ge=0, help="extra planner attempts (other seeds) for a failed H edge")
    liftoff_restarts: int = param(2, ge=0, help="extra planner calls per lift-off the tour uses; the "
                                  "shortest after shortening is kept (ours; 0 = the stored path only)")
    shorten: dict = param({}, help="motion.shorten.ShortenParams; {} = defaults, {attempts: 0} = no shortening")

    def validate(self, where: str) -> None:
        from propcover.core.params import build_params
        from propcover.motion.shorten import ShortenParams

        build_params(ShortenParams, self.shorten, f"{where}.shorten")


Piece = tuple[str, np.ndarray, np.ndarray]  # (kind, configurations (k, n), point ids (k,))


def _stored(pairs: np.ndarray, u: int, v: int) -> tuple[int, bool]:
    """Row of the unordered pair (u, v) in ``pairs`` (a < b) and whether it must be reversed."""
    a, b = (u, v) if u < v else (v, u)
    hit = np.flatnonzero((pairs[:, 0] == a) & (pairs[:, 1] == b))
    if hit.size == 0:
        raise AssemblyError(f"assembly: no stored path for LL edge {u} → {v}")
    return int(hit[0]), u > v


def _has_pair(pairs: np.ndarray, u: int, v: int) -> bool:
    """Whether the unordered pair (u, v) is a row of ``pairs`` (a < b)."""
    a, b = (u, v) if u < v else (v, u)
    return bool(np.any((pairs[:, 0] == a) & (pairs[:, 1] == b)))


def tour_pieces(ll: LLGraph, nodes: np.ndarray, ctx, p: AssemblyParams, robot, model) -> tuple[list[Piece | None], dict]:
    """One piece per tour edge (None where the H planner failed), plus counts."""
    X, pid = ll.node_xi, ll.node_point
    n = X.shape[1]
    pieces: list[Piece | None] = []
    used = {name: 0 for name in LL_NAMES.values()}
    h_edges: list[tuple[int, int, int]] = []  # (edge index, u, v)

    def surface_piece(c: int, u: int, v: int) -> Piece:
        if c == LINEAR:
            return ("contact", X[[u, v]], pid[[u, v]])
        r, rev = _stored(ll.f_pairs, u, v)
        Q = ll.f_path_xi[ll.f_path_offsets[r]:ll.f_path_offsets[r + 1]]
        Q = Q[::-1] if rev else Q
        ids = np.full(len(Q), -1, dtype=np.int64)
        ids[0], ids[-1] = pid[u], pid[v]
        return ("contact", Q, ids)

    for e, (u, v) in enumerate(zip(nodes[:-1], nodes[1:])):
        u, v = int(u), int(v)
        c = int(ll.edge_class[u, v])
        if c == NONE:
            raise AssemblyError(f"assembly: the tour uses the invalid LL edge {u} → {v}")
        used[LL_NAMES[c]] += 1
        if c in (LINEAR, PIECEWISE):
            pieces.append(surface_piece(c, u, v))
        elif c == TRANSIT:
            chain = transit_chain(ll.t_pred, u, v)
            hops = [surface_piece(int(ll.edge_class[a, b]), a, b) for a, b in zip(chain[:-1], chain[1:])]
            Q = np.concatenate([hops[0][1]] + [h[1][1:] for h in hops[1:]])
            ids = np.concatenate([hops[0][2]] + [h[2][1:] for h in hops[1:]])
            pieces.append(("contact", Q, ids))
        elif c == LIFTOFF and _has_pair(ll.g_pairs, u, v):
            r, rev = _stored(ll.g_pairs, u, v)
            Q = ll.g_path_xi[ll.g_path_offsets[r]:ll.g_path_offsets[r + 1]]
            Q = Q[::-1] if rev else Q
            ids = np.full(len(Q), -1, dtype=np.int64)
            ids[0], ids[-1] = pid[u], pid[v]
            pieces.append(("liftoff", Q, ids))
        else:  # H, or a G candidate ll_graph's lazy loop left unplanned (a tour from another solver)
            pieces.append(None)
            h_edges.append((e, u, v))
    stats = {"edges_used": used, "h_planned": len(h_edges), "h_failed": 0, "planner_failure_reasons": []}
    if h_edges:
        hu = np.array([u for _, u, _ in h_edges])
        hv = np.array([v for _, _, v in h_edges])
        res, tries = plan_liftoffs_retrying(ctx, robot, model, p.planner, X[hu], X[hv],
                                            pid[hu], pid[hv], p.seed, p.retries, "H lift-offs")
        for (e, u, v), (ok, Q, _, _) in zip(h_edges, res):
            if ok and len(Q) >= 2:
                ids = np.full(len(Q), -1, dtype=np.int64)
                ids[0], ids[-1] = pid[u], pid[v]
                Q = np.array(Q, dtype=np.float64)
                Q[0], Q[-1] = X[u], X[v]  # exact endpoints
                pieces[e] = ("liftoff", Q, ids)
                continue
            stats["h_failed"] += 1
        if stats["h_failed"]:
            stats["planner_failure_reasons"] = sorted(tries["reasons"])
    refine_pieces(pieces, ctx, p, robot, model, stats)
    stats["n"] = n
    return pieces, stats


def refine_pieces(pieces: list[Piece | None], ctx, p: AssemblyParams, robot, model, stats: dict) -> None:
    """Replace every lift-off piece by its restarted and shortened path (see the module doc)."""
    lift = [k for k, q in enumerate(pieces) if q is not None and q[0] == "liftoff"]
    if not lift or (p.liftoff_restarts == 0 and p.shorten.get("attempts", 1) == 0):
        return
    ends = [(int(pieces[k][2][0]), int(pieces[k][2][-1])) for k in lift]  # the lift-off's two point ids
    seeds = [[pair_seed(p.seed, a, b, r, step="restart") for r in range(p.liftoff_restarts)] for a, b in ends]
    shorten_seeds = [[pair_seed(p.seed, a, b, k, step="shorten") for k in range(p.liftoff_restarts + 1)]
                     for a, b in ends]
    res = refine_liftoffs(ctx, robot, model, p.planner, p.shorten,
                          [pieces[k][1] for k in lift], seeds, shorten_seeds)
    for k, (Q, _) in zip(lift, res):
        ids = np.full(len(Q), -1, dtype=np.int64)
        ids[0], ids[-1] = pieces[k][2][0], pieces[k][2][-1]
        pieces[k] = ("liftoff", Q, ids)
    before = sum(st["tool_travel_before_m"] for _, st in res)
    after = sum(st["tool_travel_after_m"] for _, st in res)
    stats["liftoff_refinement"] = {"paths": len(res), "tool_travel_before_m": before, "tool_travel_after_m": after}


def mark_visits(pieces: list[Piece]) -> list[Piece]:
    """Insert a one-configuration contact piece where a sample is reached only by lift-offs.

    A LL node with no E/F/G edge (an isolated point) is entered and left by lift-offs, and
    an open tour puts such nodes at its ends. Without a contact piece its configuration
    would be an interior lift-off row (or the path would start / end with a lift-off):
    the tool would pass the point without a stop and it would not count as covered. With
    it, the robot stops there with the tool on the surface (the verifier checks that).
    """
    out: list[Piece] = []
    for k, q in enumerate(pieces):
        kind, Q, P = q
        if kind == "liftoff" and (k == 0 or pieces[k - 1][0] == "liftoff"):
            out.append(("contact", Q[:1].copy(), P[:1].copy()))
        out.append(q)
    if out and out[-1][0] == "liftoff":
        _, Q, P = out[-1]
        out.append(("contact", Q[-1:].copy(), P[-1:].copy()))
    return out


def concatenate(pieces: list[Piece]) -> tuple[np.ndarray, np.ndarray, list[str], np.ndarray]:
    """(xi, segment, segment_kind, point_ids) of consecutive pieces (see module doc)."""
    rows, segs, kinds, ids = [], [], [], []
    for kind, Q, P in pieces:
        if not kinds:
            kinds.append(kind)
            rows.append(Q)
            ids.append(P)
            segs.append(np.zeros(len(Q), dtype=np.int64))
        elif kind == kinds[-1]:
            rows.append(Q[1:])
            ids.append(P[1:])
            segs.append(np.full(len(Q) - 1, len(kinds) - 1, dtype=np.int64))
        else:
            kinds.append(kind)
            rows.append(Q)
            ids.append(P)
            segs.append(np.full(len(Q), len(kinds) - 1, dtype=np.int64))
    return np.concatenate(rows), np.concatenate(segs), kinds, np.concatenate(ids)


def assemble(ll: LLGraph, tour: GTSPTour, ctx, p: AssemblyParams, robot, model) -> tuple[CSpacePath, dict]:
    """The CSpacePath of the tour (see module doc) and assembly counts."""
    nodes = np.asarray(tour.nodes, dtype=np.int64) // ll.heading_copies  # GTSP nodes → LL nodes
    n_points = len(np.unique(ll.node_point))
    if len(nodes) != n_points or len(np.unique(ll.node_point[nodes])) != n_points:
        raise AssemblyError(f"assembly: the LL tour has {len(nodes)} nodes at {len(np.unique(ll.node_point[nodes]))} "
                            f"distinct points; the LL graph has {n_points} points")
    if n_points == 1:
        u = int(nodes[0])
        pieces: list[Piece | None] = [("contact", ll.node_xi[[u, u]], ll.node_point[[u, u]])]
        stats = {"edges_used": {}, "h_planned": 0, "h_failed": 0, "planner_failure_reasons": []}
    else:
        pieces, stats = tour_pieces(ll, nodes, ctx, p, robot, model)
    # longest run of connected pieces (all of them unless an H edge failed)
    runs, cur = [], []
    for q in pieces:
        if q is None:
            runs.append(cur)
            cur = []
        else:
            cur.append(q)
    runs.append(cur)
    covered = [len({int(i) for _, _, P in r for i in P if i >= 0}) for r in runs]
    best = int(np.argmax(covered))
    if not runs[best]:
        raise AssemblyError(f"assembly: the lift-off planner failed on every needed H edge "
                            f"({stats['h_failed']} failed: {stats['planner_failure_reasons']}); no path exists")
    all_points = {int(i) for i in ll.node_point}
    kept_points = {int(i) for _, _, P in runs[best] for i in P if i >= 0}
    stats["uncovered_points"] = sorted(all_points - kept_points)
    xi, seg, kinds, ids = concatenate(mark_visits(runs[best]))
    cp = CSpacePath(xi=xi, segment=seg, segment_kind=kinds, point_ids=ids, dof_names=list(robot.dof_names))
    cp.check()
    stats["n_liftoffs"] = sum(1 for k in kinds if k == "liftoff")
    stats["n_configurations"] = int(len(xi))
    return cp, stats


def write_path_csv(cp: CSpacePath, tool_xyz: np.ndarray, path: Path) -> Path:
    """``path.csv``: the C-space path Ξ before time parameterisation, one configuration per row:
    its segment and kind, the surface sample it covers (−1 between samples), the tool
    position k_t(ξ) [m] and ξ by DOF name [m | rad] (docs/outputs.md)."""
    import csv

    kinds = list(cp.segment_kind)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "segment", "kind", "point_id", "tool_x", "tool_y", "tool_z", *cp.dof_names])
        for i, (seg, pid, p, x) in enumerate(zip(cp.segment, cp.point_ids, tool_xyz, cp.xi)):
            w.writerow([i, int(seg), kinds[int(seg)], int(pid), *(f"{v:.9g}" for v in p), *(f"{v:.9g}" for v in x)])
    return path


@register
class DefaultAssembly(Stage):
    """Concatenate the E/F/G/H pieces of the LL tour into Ξ with contact / lift-off labels."""

    family = "assembly"
    name = "default"
    version = "5"
    Params = AssemblyParams
    inputs = {"tour": GTSPTour, "ll": LLGraph, "ik": IKFamilies, "samples": Samples, "robot": RobotSpec,
              "collision": CollisionModel}
    outputs = {"path": CSpacePath, "tool_path": ToolPath}
    description = "C-space path Ξ from the LL-GTSP tour; H edges planned with the lift-off planner"

    def run(self, inputs, ctx):
        from propcover.plugins.robot.kinematics import Kinematics

        robot = inputs["robot"]
        cp, stats = assemble(inputs["ll"], inputs["tour"], ctx, self.params, robot, inputs["collision"])
        cp.total_points = int(len(inputs["samples"].points))  # for Table I's "covered / total"
        ll_stats = inputs["ll"].stats
        cp.n_components_after_ik = int(inputs["ik"].n_components)
        cp.n_components = int(ll_stats.get("components", inputs["ik"].n_components))
        cp.n_dropped_points = int(len(ll_stats.get("dropped_points", [])))
        cp.n_surface_pieces = int(ll_stats.get("surface_pieces", -1))
        if stats["h_failed"]:
            ctx.note(f"assembly: {stats['h_failed']} H lift-off(s) could not be planned "
                     f"({stats['planner_failure_reasons']}); kept the longest connected part, "
                     f"{len(stats['uncovered_points'])} points dropped")
        ref = stats.get("liftoff_refinement")
        if ref:
            ctx.note(f"lift-offs refined ({self.params.liftoff_restarts} restarts each, partial shortcuts): "
                     f"tool travel {ref['tool_travel_before_m']:.2f} m -> {ref['tool_travel_after_m']:.2f} m "
                     f"over {ref['paths']} lift-off(s)")
        ctx.note(f"path: {stats['n_configurations']} configurations, {len(cp.segment_kind)} segments, "
                 f"{stats['n_liftoffs']} lift-offs; tour edges per class {counts_text(stats.get('edges_used', {}))}, "
                 f"{stats['h_planned']} H edges planned")
        kin = Kinematics(robot)
        xyz, axis = kin.tool_pose(cp.xi)
        tp = ToolPath(xyz=xyz, axis=axis, segment=cp.segment.copy(), segment_kind=list(cp.segment_kind),
                      point_ids=cp.point_ids.copy(), stats=stats)
        return {"path": cp, "tool_path": tp}

    def log(self, outputs, rec, path):
        from propcover.motion.viz import log_path

        log_path(outputs["path"], outputs["tool_path"].xyz, rec, path)

    def export(self, outputs, folder: Path) -> list[Path]:
        from propcover.export.trajectory import plot_tool_path, scene_outlines

        cp, xyz = outputs["path"], outputs["tool_path"].xyz
        kinds = np.asarray(cp.segment_kind)
        contact = kinds[np.asarray(cp.segment)] == "contact"
        n_lift = int((kinds == "liftoff").sum())
        on = np.asarray(cp.point_ids) >= 0
        title = f"planned tool path: {len(kinds)} segments, {n_lift} lift-offs"
        return [write_path_csv(cp, xyz, folder / "path.csv"),
                plot_tool_path(xyz, contact, folder / "plots" / "assembly_tool_path.png", title=title,
                               outlines=scene_outlines(folder), points=xyz[on])]
