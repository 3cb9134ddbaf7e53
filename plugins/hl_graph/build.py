"""HL-GTSP construction, eq. (6): groups = IK families at the exemplars (paper III-C).

For clusters i ≠ j and families k, ℓ:
    A  f_lin(ξ_i^k, ξ_j^ℓ) and (i, j) ∈ E_C                      W = ‖ξ_i^k − ξ_j^ℓ‖_A
    B  ¬f_lin, f_S and (i, j) ∈ E_C                               W = B_1 + ℓ_S
    C  (¬f_lin, ¬f_S, (i, j) ∈ E_C) or (κ(i) ≠ κ(j), ‖p_i − p_j‖ ≤ τ_C)
                                                                  W = B_2 + ℓ_RRT(ξ̄_i, ξ̄_j)
    T  a chain of A/B edges joins them (surface transit, ours)    W = B_1 + chain cost
    D  otherwise (and C pairs whose planner call failed)          W = B_3

:class:`HLBuilder` takes these in order, one method each. What we add to the paper and
why (surface transits, the bound on cross-component planner calls): docs/stages/hl_graph.md.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from propcover.core.errors import InputError
from propcover.motion.classes import (HL_NAMES, LINEAR, NONE, OTHER, PIECEWISE, assemble_weights,
                                      class_counts, liftoff_ends, surface_transit)
from propcover.motion.cspace import a_norm
from propcover.motion.families import FamilyTable
from propcover.motion.lazy import Candidates, evaluate, pair_groups
from propcover.motion.parallel import CHUNK_PLANS, connect_pairs, pair_seed, plan_liftoffs
from propcover.plugins.gtsp.artifacts import GTSPInstance
from propcover.plugins.hl_graph.artifacts import HLGraph


@dataclass
class HLStats:
    """Counts of one HL-GTSP construction (``HLGraph.stats``, hl.json)."""

    n_clusters: int
    n_nodes: int
    n_components: int
    f_lin_checks: int = 0  # A checks: every family pair of every E_C pair
    f_S_checks: int = 0  # B checks: the pairs where f_lin failed
    neighbour_liftoff_pairs: int = 0  # E_C cluster pairs with no A, B or T edge (case C)
    cross_component_candidates: int = 0  # cluster pairs of different components within τ_C
    liftoff_candidates: int = 0  # C cluster pairs (neighbour + cross-component)
    planner_calls: int = 0  # candidates planned (all of them unless liftoffs = lazy)
    planner_failures: int = 0
    planner_failure_reasons: list[str] = field(default_factory=list)
    lazy_rounds: list[dict] = field(default_factory=list)  # one record per solve of the lazy loop
    edges: dict[str, int] = field(default_factory=dict)  # edge count per class name (C: planned or not)
    B: list[float] = field(default_factory=list)  # B_HL,1..3

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def representatives(table: FamilyTable, A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ξ̄ (N_C, n), family index (N_C,)): the exemplar family closest to the families' mean,
    ξ̄_i = argmin_{ξ ∈ Ξ_{C_i}} ‖ξ − mean(Ξ_{C_i})‖_A."""
    xb, fam = [], []
    for X in table.xi:
        E = X[0]  # (K, n) at the exemplar
        k = int(np.argmin(a_norm(E - E.mean(axis=0), A)))
        xb.append(E[k])
        fam.append(k)
    return np.array(xb), np.array(fam, dtype=np.int64)


REGION_CLUSTERS = 8  # clusters per region of the guide's windowed solve (gtsp=windowed)


def regions(xyz: np.ndarray, component: np.ndarray, size: int = REGION_CLUSTERS) -> np.ndarray:
    """(N,) region of each cluster, the HL instance's ``set_group`` for ``gtsp=windowed``:
    each component's exemplars (``xyz``) halved along their widest axis at the median (ties
    by cluster id) until a part holds at most ``size`` clusters: regions of neighbouring
    clusters, the "clusters of clusters" the guide orders at ship size (#23)."""
    out = np.empty(len(xyz), dtype=np.int64)
    parts = [np.flatnonzero(component == c) for c in np.unique(component)]
    done = 0
    while parts:
        ids = parts.pop(0)
        if len(ids) <= size:
            out[ids] = done
            done += 1
            continue
        P = xyz[ids]
        axis = int(np.argmax(P.max(axis=0) - P.min(axis=0)))
        order = ids[np.lexsort((ids, P[:, axis]))]
        h = len(order) // 2
        parts[:0] = [np.sort(order[:h]), np.sort(order[h:])]
    return out


class HLBuilder:
    """Eq. (6) step by step: :meth:`nodes`, :meth:`neighbour_edges` (A, B), :meth:`transits`
    (T), :meth:`liftoff_pairs` and :meth:`liftoff_edges` (C), :meth:`weights` (W_HL, D)."""

    def __init__(self, table: FamilyTable, robot: Any, model: Any, p: Any, ctx: Any, kin: Any = None,
                 surfaces: Any = None) -> None:
        if table.n_clusters == 0 or not len(table.xi):
            raise InputError("the HL-GTSP would be empty: the IK result has no cluster with a valid configuration "
                             "(every sample point was removed); the ik node's message says why")
        self.table, self.robot, self.model, self.p, self.ctx = table, robot, model, p, ctx
        self.kin, self.surfaces = kin, surfaces
        self.n = table.xi[0].shape[2]
        self.A = p.a_diag(self.robot)
        self.settings = p.connector_settings()

    def nodes(self) -> None:
        """One node per IK family at each exemplar; the GTSP set of a node is its cluster."""
        t = self.table
        K = t.n_families
        self.off = np.concatenate([[0], np.cumsum(K)])
        M = int(self.off[-1])
        self.node_cluster = np.repeat(np.arange(t.n_clusters), K)
        self.node_family = np.concatenate([np.arange(k) for k in K])
        self.node_xi = np.concatenate([X[0] for X in t.xi])
        self.P_ex, self.N_ex = t.points[t.exemplar], t.normals[t.exemplar]
        self.region = regions(self.P_ex, t.kappa)  # the windowed guide's groups (set_group)
        self.klass = np.full((M, M), OTHER, dtype=np.int8)
        self.klass[self.node_cluster[:, None] == self.node_cluster[None, :]] = NONE
        self.base = np.zeros((M, M))
        self.stats = HLStats(n_clusters=t.n_clusters, n_nodes=M, n_components=t.n_components)

    def _family_pairs(self, i: int, j: int) -> tuple[np.ndarray, np.ndarray]:
        """All node pairs (a, b) of clusters i and j."""
        a, b = np.meshgrid(np.arange(self.off[i], self.off[i + 1]), np.arange(self.off[j], self.off[j + 1]),
                           indexing="ij")
        return a.ravel(), b.ravel()

    def neighbour_edges(self) -> None:
        """Cases A and B: f_lin, then f_S where it fails, on every family pair of every E_C pair."""
        EC = np.asarray(self.table.exemplar_edges, dtype=np.int64).reshape(-1, 2)
        pairs = [self._family_pairs(i, j) for i, j in EC]
        ta = np.concatenate([a for a, _ in pairs]) if pairs else np.zeros(0, np.int64)
        tb = np.concatenate([b for _, b in pairs]) if pairs else np.zeros(0, np.int64)
        ci, cj = self.node_cluster[ta], self.node_cluster[tb]
        xi = self.node_xi
        res = connect_pairs(self.ctx, self.robot, self.model, self.settings, xi[ta], xi[tb], self.P_ex[ci],
                            self.N_ex[ci], self.P_ex[cj], self.N_ex[cj], desc="HL f_lin / f_S", surfaces=self.surfaces)
        lin, s_ok = res["lin"], res["s_ok"] & ~res["lin"]
        self.stats.f_lin_checks = int(len(ta))
        self.stats.f_S_checks = int((~lin).sum())
        for mask, code, cost in ((lin, LINEAR, a_norm(xi[tb] - xi[ta], self.A)), (s_ok, PIECEWISE, res["s_len"])):
            self.klass[ta[mask], tb[mask]] = self.klass[tb[mask], ta[mask]] = code
            self.base[ta[mask], tb[mask]] = self.base[tb[mask], ta[mask]] = cost[mask]
        self.fs_pairs = np.stack([ta[s_ok], tb[s_ok]], axis=1) if s_ok.any() else np.zeros((0, 2), np.int64)
        self.fs_paths = res["s_path"][s_ok] if s_ok.any() else np.zeros((0, self.settings.n_lin + 2, self.n))
        self.neighbours = (ta, tb)

    def transits(self) -> None:
        """Case T (ours): chains of A/B edges (``motion/classes.py``), if ``surface_transit``."""
        M = len(self.node_xi)
        self.t_pred = (surface_transit(self.klass, self.base) if self.p.surface_transit
                       else np.full((M, M), -1, dtype=np.int32))

    def liftoff_pairs(self, tau_c_m: float, max_cross_pairs: int) -> np.ndarray:
        """Case C cluster pairs (P, 2), a < b: E_C neighbours with no A, B or T edge, and pairs
        of different components within τ_C, at most ``max_cross_pairs`` per component pair
        (those with the smallest ‖ξ̄_i − ξ̄_j‖_A, a lower bound of ℓ_RRT)."""
        t, A = self.table, self.A
        self.xi_bar, self.rep_family = representatives(t, A)
        ta, tb = self.neighbours
        need = self.klass[ta, tb] == OTHER  # neither A, B nor T
        ci, cj = self.node_cluster[ta], self.node_cluster[tb]
        pairs = {(int(min(i, j)), int(max(i, j))) for i, j in zip(ci[need], cj[need])}
        self.stats.neighbour_liftoff_pairs = len(pairs)
        kap = t.kappa
        iu, ju = np.triu_indices(t.n_clusters, 1)
        cross = (kap[iu] != kap[ju]) & (np.linalg.norm(self.P_ex[iu] - self.P_ex[ju], axis=1) <= tau_c_m)
        iu, ju = iu[cross], ju[cross]
        self.stats.cross_component_candidates = int(len(iu))
        if max_cross_pairs > 0 and len(iu):
            dist = a_norm(self.xi_bar[iu] - self.xi_bar[ju], A)
            keep = np.zeros(len(iu), dtype=bool)
            comp_pair = np.stack([np.minimum(kap[iu], kap[ju]), np.maximum(kap[iu], kap[ju])], axis=1)
            for cp in np.unique(comp_pair, axis=0):
                idx = np.flatnonzero((comp_pair == cp).all(axis=1))
                keep[idx[np.lexsort((ju[idx], iu[idx], dist[idx]))[:max_cross_pairs]]] = True
            iu, ju = iu[keep], ju[keep]
        pairs |= {(int(i), int(j)) for i, j in zip(iu, ju)}
        return np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)

    def liftoff_edges(self, rrt_pairs: np.ndarray) -> None:
        """Case C costs: one lift-off path per cluster pair, between the representatives ξ̄;
        every family pair of the two clusters without a class gets ℓ_RRT (failures stay D).

        ``liftoffs = "lazy"`` (default) plans only the pairs the guide tour uses
        (``motion/lazy.py``: unplanned pairs cost B_2 + ‖ξ̄_i − ξ̄_j‖_A, a lower bound of ℓ_RRT);
        ``"all"`` plans every pair first (the paper)."""
        p, xb = self.p, self.xi_bar
        edges = []
        for i, j in rrt_pairs:
            a, b = self._family_pairs(int(i), int(j))
            free = self.klass[a, b] == OTHER  # not already A, B or T
            edges.append((a[free], b[free]))
        kap = self.table.kappa
        cand = Candidates(lower=a_norm(xb[rrt_pairs[:, 1]] - xb[rrt_pairs[:, 0]], self.A) if len(rrt_pairs)
                          else np.zeros(0), edges=edges,
                          group=pair_groups(kap[rrt_pairs[:, 0]], kap[rrt_pairs[:, 1]]))  # the component pair

        chunk = 1 if p.liftoffs == "lazy" else CHUNK_PLANS

        def plan(ids: np.ndarray) -> list:
            pairs = rrt_pairs[ids]
            seeds = np.array([pair_seed(p.seed, int(i), int(j)) for i, j in pairs], dtype=np.int64)
            return plan_liftoffs(self.ctx, self.robot, self.model, p.planner, xb[pairs[:, 0]], xb[pairs[:, 1]],
                                 seeds, desc="HL lift-off paths", A=self.A, chunk=chunk)

        res = evaluate(self.klass, self.base, cand, plan, self._solve, mode=p.liftoffs,
                       max_rounds=p.lazy_max_rounds, quick=lambda k, b: self._solve(k, b, quick=True),
                       batch=p.lazy_batch)
        self.klass, self.base = res.klass, res.base
        done = res.planned
        plans = [res.plans[c] for c in done]
        self.rrt_pairs = rrt_pairs[done].reshape(-1, 2)
        self.rrt_ok = np.array([r[0] for r in plans], dtype=bool)
        self.rrt_len = np.array([r[2] for r in plans], dtype=np.float64)
        self.paths = [r[1] if r[0] else np.zeros((0, self.n)) for r in plans]
        st = self.stats
        st.liftoff_candidates = int(len(rrt_pairs))
        st.planner_calls = int(len(done))
        st.planner_failures = int((~self.rrt_ok).sum())
        st.planner_failure_reasons = sorted({r[3] for r in plans if not r[0]})
        st.lazy_rounds = res.rounds

    def _solve(self, klass: np.ndarray, base: np.ndarray, quick: bool = False) -> np.ndarray:
        """The guide tour on these classes/costs, with the guide node's solver (a cache item, so
        the guide node reuses the last round's tour)."""
        W, B = assemble_weights(self.table.n_clusters, klass, base, self.p.eps)
        solver = self.p.solver.build()
        tour, _ = (solver.quick() if quick else solver).solve(self.instance(W, B, klass), self.ctx)
        return np.asarray(tour.nodes, dtype=np.int64)

    def weights(self) -> np.ndarray:
        """W_HL from the classes and base costs (B_HL,1..3 from ε); every pair left is D."""
        W, self.B = assemble_weights(self.table.n_clusters, self.klass, self.base, self.p.eps)
        self.stats.edges = class_counts(self.klass, HL_NAMES)
        self.stats.B = [float(x) for x in self.B]
        return W

    def build(self, tau_c_m: float, max_cross_pairs: int) -> tuple[GTSPInstance, HLGraph]:
        """All steps in order: the HL-GTSP instance (open path) and the HLGraph record."""
        self.nodes()
        self.neighbour_edges()
        self.transits()
        self.liftoff_edges(self.liftoff_pairs(tau_c_m, max_cross_pairs))
        W = self.weights()
        return self.instance(W), self.record()

    def instance(self, W: np.ndarray, B: np.ndarray | None = None, klass: np.ndarray | None = None) -> GTSPInstance:
        """The HL-GTSP of weights W (B, klass: its constants and classes, default those of
        :meth:`weights`; the lazy rounds pass theirs)."""
        t = self.table
        B = self.B if B is None else B
        klass = self.klass if klass is None else klass
        # the windowed solver's hints: regions of neighbouring clusters, and the lift-off ends
        return GTSPInstance(set_of_node=self.node_cluster, cost=W, open_path=True, name="hl",
                            comment=f"HL-GTSP eq. (6): {t.n_clusters} clusters, {len(self.node_xi)} IK families; "
                                    f"B = {B.tolist()}",
                            set_group=self.region, hub_nodes=liftoff_ends(klass))

    def record(self) -> HLGraph:
        t = self.table
        offsets = np.concatenate([[0], np.cumsum([len(q) for q in self.paths])]).astype(np.int64)
        path_xi = np.concatenate(self.paths) if self.paths and offsets[-1] else np.zeros((0, self.n))
        kin = self.kin
        if kin is None:
            from propcover.plugins.robot.kinematics import Kinematics

            kin = Kinematics(self.robot)
        path_tool = kin.tool_pose(path_xi)[0] if len(path_xi) else np.zeros((0, 3))
        return HLGraph(node_cluster=self.node_cluster, node_family=self.node_family, node_xi=self.node_xi,
                       exemplar=t.exemplar.copy(), exemplar_xyz=self.P_ex.copy(), kappa=t.kappa.copy(),
                       edge_class=self.klass, B=self.B, eps=float(self.p.eps), xi_bar=self.xi_bar,
                       rep_family=self.rep_family, rrt_pairs=self.rrt_pairs, rrt_ok=self.rrt_ok,
                       rrt_length=self.rrt_len, rrt_path_xi=path_xi, rrt_path_offsets=offsets,
                       rrt_path_tool=path_tool, fs_pairs=self.fs_pairs.astype(np.int64), fs_paths=self.fs_paths,
                       t_pred=self.t_pred, stats=self.stats.as_dict())


def build_hl(table: FamilyTable, robot: Any, model: Any, p: Any, tau_c_m: float, max_cross_pairs: int,
             ctx: Any, kin: Any = None, surfaces: Any = None) -> tuple[GTSPInstance, HLGraph]:
    """The HL-GTSP instance (open path) and the HLGraph record (see :class:`HLBuilder`)."""
    return HLBuilder(table, robot, model, p, ctx, kin, surfaces).build(tau_c_m, max_cross_pairs)
