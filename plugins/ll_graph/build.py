"""LL-GTSP construction, eq. (7), from the HL guide path (paper III-C end, III-D).

Guide: G = clusters and J = families of the HL tour (an open path); K_RRT = guide edges
with W_HL ≥ B_HL,2 (classes C and D: the guide's lift-offs). Ξ_LL = family j_k at every
point of cluster g_k. For points i ≠ j:
    E  f_lin and (i, j) ∈ E_c                 W = ‖ξ_i − ξ_j‖_A + Δφ_ij
    F  ¬f_lin, f_S and (i, j) ∈ E_c           W = B_1 + ℓ_S + Δφ_ij
    G  ¬E, ¬F, (ξ_i, ξ_j) ∈ Ξ_RRT, planned    W = B_2 + ℓ_RRT(ξ_i, ξ_j)
    T  a chain of E/F edges joins them        W = B_1 + chain cost (surface transit, ours)
    H  otherwise                              W = B_3
with Δφ_ij = β|φ_i − φ_j|; Ξ_RRT pairs the points of g_k and g_{k+1} for k ∈ K_RRT.

:class:`LLBuilder` takes the steps in order, one method each. Between E/F and T it runs
the steps we add to the paper (each with a param that turns it off): exemplar edges,
island continuation, dropping pieces too small for a touch-down, pruning to the nodes of
the fewest cover, and lift-off candidates between pieces. What each does, why, and the
measurements that justified it: docs/stages/ll_graph.md.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.core.params import semantic_params
from propcover.motion.classes import (LIFTOFF, LIFTOFFS, LINEAR, LL_NAMES, NONE, OTHER, PIECEWISE, TRANSIT,
                                      class_counts, liftoff_ends, surface_transit, transit_chain)
from propcover.motion.cspace import a_norm
from propcover.motion.families import FamilyTable
from propcover.motion.lazy import Candidates, evaluate, pair_groups
from propcover.motion.parallel import CHUNK_PLANS, connect_pairs, plan_liftoffs_retrying, tools
from propcover.plugins.gtsp.artifacts import GTSPInstance
from propcover.plugins.ll_graph.artifacts import LLGraph, LLSurfaceGraph
from propcover.plugins.ll_graph.continuation import island_walks, parallel_walks
from propcover.plugins.ll_graph.turns import expanded_weights, heading_vectors, plain_weights
from propcover.plugins.ll_graph.pieces import (components_of, cover_nodes, piece_liftoff_pairs, small_pieces,
                                               surface_cover, surface_pieces)


#: LL params that enter only after :meth:`LLBuilder.surface_graph` (eq. 7's isoline term and tiers,
#: the turn costs, the lazy loop's solver): not in the surface graph's cache key.
TOUR_COST_PARAMS = ("beta", "eps", "f_tier", "turn_cost", "turn_headings", "turn_weight", "turn_free_deg", "solver")


@dataclass
class LLStats:
    """Counts of one LL-GTSP construction (``LLGraph.stats``, ll.json), in the order of the steps."""

    n_points: int  # points with a node (after dropping small pieces)
    n_clusters: int
    guide_liftoffs: int  # |K_RRT|
    f_lin_checks: int = 0
    f_S_checks: int = 0
    exemplar_edges: int | None = None  # E/F edges from the guide's HL connections (None: step off)
    surface_pieces_guide_families: int = 0  # pieces with the guide's families only
    island_points_guide_families: int = 0
    island_rounds: list[dict] = field(default_factory=list)  # one record per continuation round
    dropped_points: list[int] = field(default_factory=list)  # in pieces < min_piece_points
    pruned_nodes: int = 0  # nodes outside the fewest cover's pieces
    components: int = 0  # N_conn on the points left
    surface_pieces: int = 0  # pieces of the fewest cover: a tour needs ≥ this − 1 lift-offs
    island_points: int = 0
    n_nodes: int = 0
    piece_liftoff_pairs: int = 0  # G candidates between pieces (beyond the guide's)
    liftoff_candidate_pairs: int = 0  # Ξ_RRT pairs without a class, before the per-lift-off bound
    liftoff_candidates: int = 0  # G candidates after the bound (guide + piece pairs)
    planner_calls: int = 0  # candidates planned (all of them unless liftoffs = lazy)
    planner_first_failures: int = 0
    planner_failures: int = 0
    planner_failure_reasons: list[str] = field(default_factory=list)
    lazy_rounds: list[dict] = field(default_factory=list)  # one record per solve of the lazy loop
    edges: dict[str, int] = field(default_factory=dict)  # G: planned or not
    B: list[float] = field(default_factory=list)  # B_LL,1..3

    def as_dict(self) -> dict:
        """The record as hl.json/ll.json hold it (a step that was off has no key)."""
        d = dataclasses.asdict(self)
        if d["exemplar_edges"] is None:
            del d["exemplar_edges"]
        return d


def guide_from_tour(hl: Any, tour: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(G, J, K_RRT, guide HL nodes) from the HL tour; refuses a tour that is not one node per cluster."""
    nodes = np.asarray(tour.nodes, dtype=np.int64)
    n_c = len(hl.exemplar)
    if len(nodes) != n_c or len(np.unique(hl.node_cluster[nodes])) != n_c:
        raise InputError(f"ll_graph: the HL tour has {len(nodes)} nodes over "
                         f"{len(np.unique(hl.node_cluster[nodes]))} clusters; expected one node in each of {n_c}")
    G = hl.node_cluster[nodes]
    J = hl.node_family[nodes]
    cls = hl.edge_class[nodes[:-1], nodes[1:]] if n_c > 1 else np.zeros(0, np.int8)
    K = np.flatnonzero(np.isin(cls, LIFTOFFS)).astype(np.int64)  # W ≥ B_HL,2
    return G, J, K, nodes


def _guide_polylines(hl: Any, G: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tool polylines of the guide edges (for Fig. 6): exemplar to exemplar, or the HL lift-off path."""
    segs, lift = [], []
    pair_row = {(int(a), int(b)): r for r, (a, b) in enumerate(hl.rrt_pairs)}
    for k in range(len(G) - 1):
        a, b = int(G[k]), int(G[k + 1])
        c = int(hl.edge_class[nodes[k], nodes[k + 1]])
        line = hl.exemplar_xyz[[a, b]]
        if c == TRANSIT:  # through the chain's exemplars
            line = hl.exemplar_xyz[hl.node_cluster[transit_chain(hl.t_pred, int(nodes[k]), int(nodes[k + 1]))]]
        if c == LIFTOFF:
            r = pair_row.get((min(a, b), max(a, b)))
            if r is not None and hl.rrt_ok[r]:
                q = hl.rrt_path_tool[hl.rrt_path_offsets[r]:hl.rrt_path_offsets[r + 1]]
                line = q if a < b else q[::-1]
        segs.append(line)
        lift.append(c in LIFTOFFS)
    offsets = np.concatenate([[0], np.cumsum([len(s) for s in segs])]).astype(np.int64)
    xyz = np.concatenate(segs) if segs else np.zeros((0, 3))
    return xyz, offsets, np.array(lift, dtype=bool)


def _hl_path(hl: Any, a: int, b: int) -> np.ndarray:
    """Configurations of the HL surface connection a → b (A: the segment, B: its f_S path,
    T: its chain of A/B hops through other exemplar families)."""
    c = int(hl.edge_class[a, b])
    if c == TRANSIT:
        chain = transit_chain(hl.t_pred, a, b)
        hops = [_hl_path(hl, x, y) for x, y in zip(chain[:-1], chain[1:])]
        return np.concatenate([hops[0]] + [h[1:] for h in hops[1:]])
    if c == LINEAR:
        return hl.node_xi[[a, b]]
    hit = np.flatnonzero((hl.fs_pairs[:, 0] == a) & (hl.fs_pairs[:, 1] == b))
    if hit.size:
        return hl.fs_paths[hit[0]]
    hit = np.flatnonzero((hl.fs_pairs[:, 0] == b) & (hl.fs_pairs[:, 1] == a))
    return hl.fs_paths[hit[0]][::-1]


def _exemplar_edges(hl: Any, hl_nodes: np.ndarray, node_of_point: np.ndarray, node_xi: np.ndarray, klass: np.ndarray,
                    base: np.ndarray, f_pairs: list, f_paths: list, A: np.ndarray, beta_phi: np.ndarray) -> int:
    """Add the guide's HL surface connections between its exemplar nodes as LL edges (in place).

    The LL node of a cluster's exemplar has the guide family's exemplar solution, the very
    configuration the HL-GTSP connected, with the same f_lin / f_S checks; exemplars are
    not E_c neighbours, so eq. (7) alone would not see these connections, and a guide
    edge of class A/B/T could end up a lift-off in the LL tour. Every A/B connection
    between two guide nodes becomes an E/F edge; a guide edge of class T (consecutive
    guide nodes) becomes an F edge whose path is its chain of HL hops. Appends to
    ``f_pairs`` / ``f_paths`` (a < b, oriented a → b); returns the number of edges added.
    """
    cl = hl.node_cluster[hl_nodes]
    lnode = node_of_point[hl.exemplar[cl]]
    same = np.all(np.isclose(node_xi[lnode], hl.node_xi[hl_nodes]), axis=1)
    added = 0
    for i in range(len(hl_nodes)):
        for j in range(i + 1, len(hl_nodes)):
            a, b, u, v = int(hl_nodes[i]), int(hl_nodes[j]), int(lnode[i]), int(lnode[j])
            c = int(hl.edge_class[a, b])
            ok = c in (LINEAR, PIECEWISE) or (c == TRANSIT and j == i + 1)
            if not ok or not (same[i] and same[j]) or klass[u, v] != OTHER:
                continue
            dphi = abs(beta_phi[hl.exemplar[cl[i]]] - beta_phi[hl.exemplar[cl[j]]])
            if c == LINEAR:
                cost = float(a_norm(node_xi[v] - node_xi[u], A)) + dphi
            else:
                Q = np.array(_hl_path(hl, a, b))
                Q[0], Q[-1] = node_xi[u], node_xi[v]
                cost = float(np.sum(a_norm(np.diff(Q, axis=0), A))) + dphi
                f_pairs.append((min(u, v), max(u, v)))
                f_paths.append(Q if u < v else Q[::-1])
                c = PIECEWISE
            klass[u, v] = klass[v, u] = c
            base[u, v] = base[v, u] = cost
            added += 1
    return added


def _grow(klass: np.ndarray, base: np.ndarray, M: int) -> tuple[np.ndarray, np.ndarray]:
    """klass/base padded to M nodes (new pairs OTHER with cost 0, new diagonal NONE)."""
    m = len(klass)
    k2 = np.full((M, M), OTHER, dtype=np.int8)
    k2[:m, :m] = klass
    k2[np.arange(m, M), np.arange(m, M)] = NONE
    b2 = np.zeros((M, M))
    b2[:m, :m] = base
    return k2, b2


def _new_point_pairs(E: np.ndarray, node_point: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """Node pairs (u, v) over the point edges E with u or v ≥ start (the nodes just added)."""
    by_point: dict[int, list[int]] = {}
    for m, q in enumerate(node_point.tolist()):
        by_point.setdefault(q, []).append(m)
    ta, tb = [], []
    for i, j in E.tolist():
        for u in by_point.get(i, ()):
            for v in by_point.get(j, ()):
                if u >= start or v >= start:
                    ta.append(u)
                    tb.append(v)
    return np.array(ta, dtype=np.int64), np.array(tb, dtype=np.int64)


def _keep_nodes(keep: np.ndarray, arrays: list[np.ndarray], klass: np.ndarray, base: np.ndarray,
                f_pairs: list[tuple[int, int]], f_paths: list[np.ndarray]) -> tuple:
    """The LL graph on the nodes ``keep`` (bool (M,)), in their order: (arrays, klass, base,
    f_pairs, f_paths) with node ids renumbered and F paths at dropped nodes left out."""
    new = np.cumsum(keep) - 1
    pairs, paths = [], []
    for (a, b), Q in zip(f_pairs, f_paths):
        if keep[a] and keep[b]:
            pairs.append((int(new[a]), int(new[b])))
            paths.append(Q)
    return [x[keep] for x in arrays], klass[np.ix_(keep, keep)], base[np.ix_(keep, keep)], pairs, paths


class LLBuilder:
    """Eq. (7) step by step on the guide's nodes Ξ_LL; the graph grows and shrinks in place.

    State: per node ``node_point``, ``node_cluster``, ``node_family`` (−1 for a node the
    island continuation added) and ``node_xi``; per node pair the class ``klass`` and base
    cost ``base``; the F edges ``f_pairs`` (a < b) with their paths ``f_paths`` (a → b)."""

    def __init__(self, table: FamilyTable, hl: Any, tour: Any, robot: Any, model: Any, p: Any, ctx: Any,
                 kin: Any = None, surfaces: Any = None) -> None:
        self.table, self.hl, self.robot, self.model, self.p, self.ctx = table, hl, robot, model, p, ctx
        self.kin, self.surfaces = kin, surfaces
        self.n = table.xi[0].shape[2]
        self.A = p.a_diag(self.robot)
        self.settings = p.connector_settings()
        self.G, self.J, self.K_rrt, self.hl_nodes = guide_from_tour(hl, tour)
        self.beta_phi = p.beta * table.phi
        self.f_pairs: list[tuple[int, int]] = []
        self.f_paths: list[np.ndarray] = []
        self._headings: np.ndarray | None = None  # per point, with turn_cost = headings

    # ---- Ξ_LL --------------------------------------------------------------------------------
    def guide_nodes(self) -> None:
        """Ξ_LL in guide order: family j_k at every point of cluster g_k."""
        t = self.table
        pts, clu, fam, xis = [], [], [], []
        for g, j in zip(self.G, self.J):
            mem = t.members[g]
            pts.append(mem)
            clu.append(np.full(len(mem), g))
            fam.append(np.full(len(mem), j))
            xis.append(t.xi[g][:, j])
        self.node_point = np.concatenate(pts).astype(np.int64)
        self.node_cluster = np.concatenate(clu).astype(np.int64)
        self.node_family = np.concatenate(fam).astype(np.int64)
        self.node_xi = np.concatenate(xis)
        M0 = len(self.node_point)
        self.node_of_point = np.full(len(t.points), -1, dtype=np.int64)
        self.node_of_point[self.node_point] = np.arange(M0)
        self.klass = np.full((M0, M0), OTHER, dtype=np.int8)
        np.fill_diagonal(self.klass, NONE)
        self.base = np.zeros((M0, M0))
        self.stats = LLStats(n_points=M0, n_clusters=len(self.G), guide_liftoffs=int(len(self.K_rrt)))

    def _connect(self, ta: np.ndarray, tb: np.ndarray, desc: str, how: Any = None) -> tuple[int, int]:
        """E/F checks on the node pairs (ta, tb); (checks, f_S checks)."""
        pa, pb = self.node_point[ta], self.node_point[tb]
        Pp, Np = self.table.points, self.table.normals
        xi, klass, base = self.node_xi, self.klass, self.base
        res = connect_pairs(self.ctx, self.robot, self.model, how or self.settings, xi[ta], xi[tb], Pp[pa], Np[pa],
                            Pp[pb], Np[pb], desc=desc, surfaces=self.surfaces)
        lin, s_ok = res["lin"], res["s_ok"] & ~res["lin"]
        dphi = np.abs(self.beta_phi[pa] - self.beta_phi[pb])
        for mask, code, cost in ((lin, LINEAR, a_norm(xi[tb] - xi[ta], self.A) + dphi),
                                 (s_ok, PIECEWISE, res["s_len"] + dphi)):
            klass[ta[mask], tb[mask]] = klass[tb[mask], ta[mask]] = code
            base[ta[mask], tb[mask]] = base[tb[mask], ta[mask]] = cost[mask]
        self.f_pairs.extend((int(min(a, b)), int(max(a, b))) for a, b in zip(ta[s_ok], tb[s_ok]))
        self.f_paths.extend(Q if a < b else Q[::-1] for a, b, Q in zip(ta[s_ok], tb[s_ok], res["s_path"][s_ok]))
        return int(len(ta)), int((~lin).sum())

    def point_edges(self) -> None:
        """Cases E and F on the point adjacency E_c."""
        E, nop = self.table.point_edges, self.node_of_point
        self.stats.f_lin_checks, self.stats.f_S_checks = self._connect(nop[E[:, 0]], nop[E[:, 1]], "LL f_lin / f_S")

    def exemplar_edges(self) -> None:
        """(ours) The guide's HL A/B connections between its exemplar nodes as E/F edges."""
        if self.p.exemplar_edges:
            self.stats.exemplar_edges = _exemplar_edges(self.hl, self.hl_nodes, self.node_of_point, self.node_xi,
                                                        self.klass, self.base, self.f_pairs, self.f_paths, self.A,
                                                        self.beta_phi)

    def guide_cover(self) -> None:
        """The surface pieces with the guide's families only: (pieces, island points, main-piece nodes)."""
        self.cover = surface_cover(self.klass, self.node_point, self.table)
        self.stats.surface_pieces_guide_families = self.cover[0]
        self.stats.island_points_guide_families = int(len(self.cover[1]))

    # ---- the steps we add (docs/stages/ll_graph.md) -------------------------------------------
    def island_rounds(self) -> None:
        """(ours) Carry the main piece's configurations into the island points by surface walks
        and repaired IK, ``island_rounds`` times or until a round joins no island point."""
        p, t, E = self.p, self.table, self.table.point_edges
        log: list[dict] = []
        if p.island_rounds:
            rep_settings = dataclasses.replace(self.settings, ik_repair=True)
            con = tools(self.robot, self.model, rep_settings, self.surfaces)
        for r in range(p.island_rounds):
            _, islands, main = self.cover
            walker = parallel_walks(self.ctx, self.robot, self.model, rep_settings, self.surfaces, p.island_tilt,
                                    f"LL island walks, round {r + 1}")
            ip, seed, walk_ok, walks, walk_len, inward = island_walks(walker, E, islands, self.node_point, main,
                                                                      self.node_xi, t, p.island_seed_hops,
                                                                      p.island_outward)
            if not len(ip):
                break
            Pi, Ni = t.points[ip], t.normals[ip]
            X = np.array([w[-1] for w in walks])
            rest = np.flatnonzero(~walk_ok & inward)  # no walk in: a repaired IK solution, joined by E/F if it can be
            ok = walk_ok.copy()
            if len(rest):
                X[rest], ok[rest] = con.ik.solve(Pi[rest], Ni[rest], self.node_xi[seed[rest]])
            if not ok.any():
                log.append({"round": r + 1, "island_points": int(len(islands)), "seeds": int(len(ip)),
                            "nodes_added": 0})
                break
            start = len(self.node_point)
            new = start + np.cumsum(ok) - 1  # node id of each kept seed
            self._add_nodes(ip[ok], X[ok])
            for k in np.flatnonzero(walk_ok):  # the walk is an F edge seed → new node
                u, w = int(seed[k]), int(new[k])
                cost = float(walk_len[k] + abs(self.beta_phi[self.node_point[u]] - self.beta_phi[self.node_point[w]]))
                self.klass[u, w] = self.klass[w, u] = PIECEWISE
                self.base[u, w] = self.base[w, u] = cost
                self.f_pairs.append((min(u, w), max(u, w)))
                self.f_paths.append(walks[k] if u < w else walks[k][::-1])
            ta, tb = _new_point_pairs(E, self.node_point, start)
            todo = self.klass[ta, tb] == OTHER
            n_checks, _ = self._connect(ta[todo], tb[todo], f"LL island continuation, round {r + 1}", rep_settings)
            self.cover = surface_cover(self.klass, self.node_point, t)
            c_r, isl_r, _ = self.cover
            log.append({"round": r + 1, "island_points": int(len(islands)), "seeds": int(len(ip)),
                        "walks": int(walk_ok.sum()), "outward_walks": int((walk_ok & ~inward).sum()),
                        "nodes_added": int(ok.sum()), "checks": n_checks, "surface_pieces": int(c_r),
                        "island_points_after": int(len(isl_r))})
            if len(isl_r) >= len(islands):  # none joined: another round would seed from the same nodes
                break
        self.stats.island_rounds = log

    def _add_nodes(self, points: np.ndarray, xi: np.ndarray) -> None:
        """New nodes (family −1) at ``points`` with configurations ``xi``; their pairs start OTHER."""
        self.node_point = np.concatenate([self.node_point, points])
        self.node_cluster = np.concatenate([self.node_cluster, self.table.cluster_of_point[points]])
        self.node_family = np.concatenate([self.node_family, np.full(len(points), -1, dtype=np.int64)])
        self.node_xi = np.concatenate([self.node_xi, xi])
        self.klass, self.base = _grow(self.klass, self.base, len(self.node_point))

    def _keep(self, keep: np.ndarray) -> None:
        """The graph on the nodes ``keep`` (bool (M,)), renumbered in their order."""
        (self.node_point, self.node_cluster, self.node_family, self.node_xi), self.klass, self.base, \
            self.f_pairs, self.f_paths = _keep_nodes(keep, [self.node_point, self.node_cluster, self.node_family,
                                                            self.node_xi], self.klass, self.base, self.f_pairs,
                                                     self.f_paths)

    def drop_small_pieces(self) -> None:
        """(ours) Points whose every node lies in a piece of < ``min_piece_points`` points of its
        own are not covered (as points without IK are not)."""
        p = self.p
        dropped = small_pieces(self.klass, self.node_point, p.min_piece_points, self.table)
        if len(dropped) == len(np.unique(self.node_point)):
            raise InputError(f"ll_graph: every surface piece has fewer than min_piece_points = {p.min_piece_points} "
                             "points, so no point is left to cover; lower ll_graph.min_piece_points (1 keeps all)")
        if len(dropped):
            self._keep(~np.isin(self.node_point, dropped))
        self.stats.dropped_points = [int(q) for q in dropped]

    def prune_to_cover(self) -> None:
        """(ours) Only the nodes of the fewest cover's pieces are offered to the tour; then the
        point, component and piece counts of what is left."""
        st = self.stats
        st.pruned_nodes = 0
        if self.p.cover_nodes_only:
            in_cover = cover_nodes(self.klass, self.node_point)
            st.pruned_nodes = int((~in_cover).sum())
            if not in_cover.all():
                self._keep(in_cover)
        pts = np.unique(self.node_point)
        st.n_points = int(len(pts))
        st.components = components_of(self.table, pts)
        st.surface_pieces, isl, _ = surface_cover(self.klass, self.node_point, self.table)
        st.island_points = int(len(isl))
        st.n_nodes = len(self.node_point)

    # ---- T, G, W -------------------------------------------------------------------------------
    def transits(self) -> None:
        """Case T (ours): chains of E/F edges (``motion/classes.py``), if ``surface_transit``.
        T pairs already there (the surface graph's, costed without β) are costed again: same pairs."""
        M = len(self.node_point)
        self.klass[self.klass == TRANSIT] = OTHER
        self.t_pred = (surface_transit(self.klass, self.base) if self.p.surface_transit
                       else np.full((M, M), -1, dtype=np.int32))

    def liftoff_pairs(self) -> np.ndarray:
        """Case G candidates (P, 2), a < b: for each guide lift-off k ∈ K_RRT the point pairs of
        g_k × g_{k+1} without a class, at most ``max_liftoff_pairs`` (the smallest ‖ξ_i − ξ_j‖_A,
        a lower bound of ℓ_RRT); then (ours) ``piece_liftoff_pairs`` between every two pieces."""
        p, klass, xi, nc, G = self.p, self.klass, self.node_xi, self.node_cluster, self.G
        cand: dict[tuple[int, int], None] = {}
        n_pairs_total = 0
        for k in self.K_rrt:
            a, b = np.meshgrid(np.flatnonzero(nc == G[k]), np.flatnonzero(nc == G[k + 1]), indexing="ij")
            a, b = a.ravel(), b.ravel()
            free = klass[a, b] == OTHER
            a, b = a[free], b[free]
            n_pairs_total += len(a)
            if p.max_liftoff_pairs > 0 and len(a) > p.max_liftoff_pairs:
                d = a_norm(xi[a] - xi[b], self.A)
                keep = np.lexsort((b, a, d))[:p.max_liftoff_pairs]
                a, b = a[keep], b[keep]
            for u, v in zip(a, b):
                cand[(int(min(u, v)), int(max(u, v)))] = None
        n_guide_pairs = len(cand)
        if p.piece_liftoff_pairs > 0:
            for u, v in piece_liftoff_pairs(klass, self.node_point, xi, self.A, p.piece_liftoff_pairs):
                cand[(u, v)] = None
        self.stats.piece_liftoff_pairs = int(len(cand) - n_guide_pairs)
        self.stats.liftoff_candidate_pairs = int(n_pairs_total)
        return np.array(list(cand), dtype=np.int64).reshape(-1, 2)

    def liftoff_edges(self, g_pairs: np.ndarray) -> None:
        """Case G costs: one lift-off path per candidate (retried with other seeds where the
        first call spent its budget); failed candidates stay H.

        ``liftoffs = "lazy"`` plans only the candidates the LL tour uses (``motion/lazy.py``:
        unplanned ones cost B_2 + ‖ξ_i − ξ_j‖_A, a lower bound of ℓ_RRT); ``"all"`` (default)
        plans every candidate first (the paper)."""
        p, st, xi = self.p, self.stats, self.node_xi
        u, v = g_pairs[:, 0], g_pairs[:, 1]
        piece = surface_pieces(self.klass, self.node_point)[0]
        cand = Candidates(lower=a_norm(xi[v] - xi[u], self.A) if len(g_pairs) else np.zeros(0),
                          edges=[(np.array([a]), np.array([b])) for a, b in g_pairs.tolist()],
                          group=pair_groups(piece[u], piece[v]))  # the pair of surface pieces it joins
        st.planner_first_failures = 0
        reasons: set[str] = set()

        chunk = 1 if p.liftoffs == "lazy" else CHUNK_PLANS

        def plan(ids: np.ndarray) -> list:
            pairs = g_pairs[ids]
            plans, tries = plan_liftoffs_retrying(self.ctx, self.robot, self.model, p.planner,
                                                  xi[pairs[:, 0]], xi[pairs[:, 1]], self.node_point[pairs[:, 0]],
                                                  self.node_point[pairs[:, 1]], p.seed, p.liftoff_retries,
                                                  "LL lift-off paths", A=self.A, chunk=chunk)
            st.planner_first_failures += tries["first_failures"]
            reasons.update(r[3] for r in plans if not r[0])
            return plans

        res = evaluate(self.klass, self.base, cand, plan, self._solve, mode=p.liftoffs,
                       max_rounds=p.lazy_max_rounds, quick=lambda k, b: self._solve(k, b, quick=True),
                       batch=p.lazy_batch)
        self.klass, self.base = res.klass, res.base
        done = res.planned
        ok = np.array([res.plans[c][0] for c in done], dtype=bool)
        keep = done[ok]
        st.liftoff_candidates = int(len(g_pairs))
        st.planner_calls = int(len(done))
        st.planner_failures = int((~ok).sum())
        st.planner_failure_reasons = sorted(reasons)
        st.lazy_rounds = res.rounds
        self.g_pairs = g_pairs[keep].reshape(-1, 2)
        self.g_len = np.array([res.plans[c][2] for c in keep], dtype=np.float64)
        self.g_paths = [res.plans[c][1] for c in keep]

    def _solve(self, klass: np.ndarray, base: np.ndarray, quick: bool = False) -> np.ndarray:
        """The LL tour's nodes on these classes/costs, with the tour node's solver (a cache item,
        so the tour node reuses the last round's tour)."""
        W, B = self._weights(klass, base)
        solver = self.p.solver.build()
        tour, _ = (solver.quick() if quick else solver).solve(self.instance(W, B, klass), self.ctx)
        return np.asarray(tour.nodes, dtype=np.int64) // self.heading_copies

    @property
    def heading_copies(self) -> int:
        """GTSP nodes per LL node: ``turn_headings`` with ``turn_cost = headings``, else 1."""
        return int(self.p.turn_headings) if self.p.turn_cost == "headings" else 1

    def _weights(self, klass: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(W, B) of the GTSP instance: eq. (7), or its direction-expanded form (``turns.py``)."""
        p, M = self.p, len(self.node_point)
        if self.heading_copies == 1:
            return plain_weights(M, klass, base, p.eps, p.f_tier)
        t = self.table
        if self._headings is None:
            self._headings = heading_vectors(t.points, t.normals, t.phi, t.point_edges, self.heading_copies)
        return expanded_weights(M, klass, base, t.points[self.node_point], self._headings[self.node_point],
                                p.turn_weight, p.turn_free_deg, p.eps, p.f_tier)

    def weights(self) -> np.ndarray:
        """W_LL from the classes and base costs (B_LL,1..3 from ε); every pair left is H."""
        W, self.B = self._weights(self.klass, self.base)
        self.stats.edges = class_counts(self.klass, LL_NAMES)
        self.stats.B = [float(x) for x in self.B]
        return W

    def build(self, inputs: dict[str, Any] | None = None) -> tuple[GTSPInstance, LLGraph]:
        """All steps in order: the LL-GTSP instance (open path, one set per point) and the LLGraph record.

        The steps up to the lift-offs are :meth:`surface_graph`, cached below the node when
        ``inputs`` (the stage's input artifacts) are given; then eq. (7)'s isoline term, the
        T costs, the lift-offs of the lazy loop, and the weights."""
        self.restore(self.surface_graph(inputs))
        self.isoline_terms()
        self.transits()
        if not self.liftoffs_planned:
            self.liftoff_edges(self.liftoff_pairs())
        W = self.weights()
        return self.instance(W), self.record()

    def surface_graph(self, inputs: dict[str, Any] | None = None) -> LLSurfaceGraph:
        """The steps that no cost of the tour decides (E/F, exemplar edges, islands, small pieces,
        the cover, T classes, and with ``liftoffs = all`` every lift-off), with Δφ = 0.

        Their choices read classes and ‖Δξ‖_A, never ``base``, and ``isoline_terms`` adds β|Δφ|
        to the same E/F costs afterwards with the same float operation, so the graph is the
        one a direct build gives, bit for bit (tests/plugins/ll_graph/test_surface_graph.py).
        With ``inputs`` it is a cache item keyed by them and the params except
        ``TOUR_COST_PARAMS``: a sweep over β or the turn terms plans no lift-off again."""
        def compute() -> dict[str, Any]:
            beta_phi, self.beta_phi = self.beta_phi, np.zeros_like(self.beta_phi)
            try:
                self.guide_nodes()
                self.point_edges()
                self.exemplar_edges()
                self.guide_cover()
                self.island_rounds()
                self.drop_small_pieces()
                self.prune_to_cover()
                self.transits()
                planned = self.p.liftoffs == "all"  # the lazy loop needs the tour, so β
                if planned:
                    self.liftoff_edges(self.liftoff_pairs())
            finally:
                self.beta_phi = beta_phi
            g_pairs = self.g_pairs if planned else np.zeros((0, 2), dtype=np.int64)
            return {"graph": LLSurfaceGraph(
                node_point=self.node_point, node_cluster=self.node_cluster, node_family=self.node_family,
                node_xi=self.node_xi, klass=self.klass, base=self.base,
                f_pairs=np.array(self.f_pairs, dtype=np.int64).reshape(-1, 2), f_paths=list(self.f_paths),
                liftoffs_planned=planned, g_pairs=np.asarray(g_pairs, dtype=np.int64).reshape(-1, 2),
                g_len=np.asarray(self.g_len if planned else np.zeros(0), dtype=np.float64),
                g_paths=list(self.g_paths) if planned else [], stats=self.stats.as_dict())}

        item = getattr(self.ctx, "item", None)
        if inputs is None or item is None:
            return compute()["graph"]
        params = {k: v for k, v in semantic_params(self.p).items() if k not in TOUR_COST_PARAMS}
        out, _ = item("ll_graph/surface_graph", LLBuilder, params, inputs, compute)
        return out["graph"]

    def restore(self, g: LLSurfaceGraph) -> None:
        """The builder's state after :meth:`surface_graph` (copies: the later steps work in place)."""
        self.node_point, self.node_cluster, self.node_family = g.node_point, g.node_cluster, g.node_family
        self.node_xi, self.klass, self.base = g.node_xi, g.klass.copy(), g.base.copy()
        self.f_pairs = [(int(a), int(b)) for a, b in g.f_pairs.tolist()]
        self.f_paths = list(g.f_paths)
        self.liftoffs_planned = bool(g.liftoffs_planned)
        if self.liftoffs_planned:
            self.g_pairs, self.g_len, self.g_paths = g.g_pairs, g.g_len, list(g.g_paths)
        self.stats = LLStats(**g.stats)

    def isoline_terms(self) -> None:
        """Eq. (7)'s Δφ_ij = β|φ_i − φ_j| on every E and F edge (the surface graph's costs are C-space alone)."""
        a, b = np.nonzero((self.klass == LINEAR) | (self.klass == PIECEWISE))
        pp = self.node_point
        self.base[a, b] = self.base[a, b] + np.abs(self.beta_phi[pp[a]] - self.beta_phi[pp[b]])

    def instance(self, W: np.ndarray, B: np.ndarray | None = None, klass: np.ndarray | None = None) -> GTSPInstance:
        """The GTSP sets are the points, in the order of their first node (B, klass: the
        constants and classes of W, default those of :meth:`weights`; the lazy rounds pass theirs)."""
        B = self.B if B is None else B
        klass = self.klass if klass is None else klass
        K = self.heading_copies
        pts_u, first = np.unique(self.node_point, return_index=True)
        set_of_point = np.full(len(self.table.points), -1, dtype=np.int64)
        set_of_point[pts_u[np.argsort(first)]] = np.arange(len(pts_u))
        turns = f"; {K} heading copies per node (turn_weight {self.p.turn_weight})" if K > 1 else ""
        # the windowed solver's hints: a set's group is its point's cluster; the hubs are the
        # ends of the planned lift-offs (class G), every heading copy of them
        ends = liftoff_ends(klass)
        return GTSPInstance(set_of_node=np.repeat(set_of_point[self.node_point], K), cost=W, open_path=True,
                            name="ll", comment=f"LL-GTSP eq. (7): {len(pts_u)} points, {len(self.node_point)} "
                                               f"nodes; beta = {self.p.beta}; B = {B.tolist()}{turns}",
                            set_group=self.node_cluster[np.sort(first)],
                            hub_nodes=(ends[:, None] * K + np.arange(K)).reshape(-1))

    def record(self) -> LLGraph:
        p, n, hl = self.p, self.n, self.hl
        f_off = np.concatenate([[0], np.cumsum([len(q) for q in self.f_paths])]).astype(np.int64)
        f_xi = np.concatenate(self.f_paths) if self.f_paths else np.zeros((0, n))
        f_pairs_arr = np.array(self.f_pairs, dtype=np.int64).reshape(-1, 2)
        offsets = np.concatenate([[0], np.cumsum([len(q) for q in self.g_paths])]).astype(np.int64)
        g_xi = np.concatenate(self.g_paths) if self.g_paths else np.zeros((0, n))
        kin = self.kin
        if kin is None:
            from propcover.plugins.robot.kinematics import Kinematics

            kin = Kinematics(self.robot)
        g_tool = kin.tool_pose(g_xi)[0] if len(g_xi) else np.zeros((0, 3))
        gxyz, goff, glift = _guide_polylines(hl, self.G, self.hl_nodes)
        rule = (f"for each of the {len(self.K_rrt)} guide lift-offs, the "
                + (f"{p.max_liftoff_pairs} point pairs" if p.max_liftoff_pairs > 0 else "all point pairs")
                + " between the two clusters with the smallest ‖ξ_i − ξ_j‖_A (not already E/F)")
        return LLGraph(guide_clusters=self.G.astype(np.int64), guide_families=self.J.astype(np.int64),
                       k_rrt=self.K_rrt, node_point=self.node_point, node_cluster=self.node_cluster,
                       node_family=self.node_family, node_xi=self.node_xi, edge_class=self.klass, B=self.B,
                       eps=float(p.eps), beta=float(p.beta), f_pairs=f_pairs_arr, f_path_xi=f_xi,
                       f_path_offsets=f_off, g_pairs=self.g_pairs, g_length=self.g_len, g_path_xi=g_xi,
                       g_path_offsets=offsets, g_path_tool=g_tool, guide_xyz=gxyz, guide_offsets=goff,
                       guide_liftoff=glift, guide_exemplar_xyz=hl.exemplar_xyz[self.G], t_pred=self.t_pred,
                       liftoff_rule=rule, stats=self.stats.as_dict(), heading_copies=self.heading_copies)


def build_ll(table: FamilyTable, hl: Any, tour: Any, robot: Any, model: Any, p: Any, ctx: Any,
             kin: Any = None, surfaces: Any = None, inputs: dict[str, Any] | None = None
             ) -> tuple[GTSPInstance, LLGraph]:
    """The LL-GTSP instance (open path, one set per point) and the LLGraph record (:class:`LLBuilder`);
    ``inputs``: the stage's input artifacts, which key the cached surface graph."""
    return LLBuilder(table, hl, tour, robot, model, p, ctx, kin, surfaces).build(inputs)
