"""A GTSP solved in windows along a coarse tour (``gtsp/windowed``, issue #23 point 2).

One LL-GTSP over every point does not scale to a ship propeller (~28,000 points), and on
Test 2 its single LKH solve is a quarter of a cold run. The paper's hierarchy already says
how to split it: the tour runs cluster by cluster. So, with the instance's hints
(``GTSPInstance.set_group``: the clusters; ``hub_nodes``: the ends of the planned lift-offs):

1. **Coarse tour.** One representative set per group (its medoid in set-to-set cost), plus
   every set that holds a hub node, solved as one GTSP. It fixes the order of the groups,
   which surface piece follows which, and over which lift-off.
2. **Windows.** The coarse tour is cut into windows of at most ``window_sets`` sets (a set
   that is not on the coarse level goes with its group's representative), each cut at the
   dearest coarse step among the positions that leave at least half a window on the left:
   a lift-off between pieces when there is one. Each window's entry and exit nodes are fixed
   before any window is solved (the cheapest crossing near the coarse tour's own, ``_crossing``),
   so the windows are independent: solved in parallel, each an open path from its entry to
   its exit.
3. **Seams.** Around each window boundary, ``seam_sets`` sets on either side are solved again
   between their fixed neighbours and kept when cheaper (the seams are disjoint: in parallel).
4. **Nodes.** The exact node choice for the final set order (the layered DP).

Every solve is the inner backend with its own seed and count budgets, and no step depends on
the worker count, so the tour is a function of the instance and the params. An instance
without ``set_group``, or of at most ``window_sets`` sets, is solved whole by the inner backend
(the same tour). Memory and time grow with the window, not the instance, except for the
coarse level and the dense cost matrix the instance holds today.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from propcover.core.errors import VerificationError
from propcover.plugins.gtsp.artifacts import GTSPInstance, tour_cost
from propcover.plugins.gtsp.common import best_nodes_for_order, closed_form

Mapper = Callable[[Callable[[Any], Any], Sequence[Any], str], list]


@dataclass
class WindowStats:
    """What the windowed solve did (ctx.note; not part of the tour)."""

    coarse_sets: int = 0
    coarse_cost: float = 0.0
    windows: list[int] = field(default_factory=list)  # sets per window, in tour order
    cost_windows: float = 0.0  # the joined windows' cost, before seams and the node DP
    seams_improved: int = 0
    seams: int = 0
    cost: float = 0.0

    def text(self) -> str:
        if not self.windows:
            return "solved whole (no set_group hint, or no more sets than window_sets)"
        w = self.windows
        return (f"coarse tour over {self.coarse_sets} sets (cost {self.coarse_cost:.6g}); {len(w)} windows of "
                f"{min(w)}–{max(w)} sets: cost {self.cost_windows:.6g}, {self.seams_improved} of {self.seams} seams "
                f"improved, {self.cost:.6g} after the node choice")


def solve_sub(job: tuple[GTSPInstance, str, dict[str, Any]]) -> np.ndarray:
    """(instance, backend, options) → the backend's tour nodes (a pool worker's unit of work)."""
    from propcover.plugins.gtsp.api import solve

    inst, backend, opts = job
    return solve(inst, backend, **opts).nodes


def group_ids(inst: GTSPInstance) -> np.ndarray:
    """(m,) 0-based group of each set (the hint, renumbered)."""
    return np.unique(inst.set_group, return_inverse=True)[1].astype(np.int64)


def representatives(inst: GTSPInstance, group: np.ndarray, members: list[np.ndarray]) -> np.ndarray:
    """(G,) the medoid set of each group: the smallest sum of the cheapest edges to and from
    every other set of the group (ties: the lowest set id)."""
    C = inst.cost
    son = inst.set_of_node
    reps = np.empty(int(group.max()) + 1, dtype=np.int64)
    order = np.argsort(group, kind="stable")
    bounds = np.searchsorted(group[order], np.arange(len(reps) + 1))
    for g in range(len(reps)):
        S = order[bounds[g]:bounds[g + 1]]
        if len(S) == 1:
            reps[g] = S[0]
            continue
        nodes = nodes_of(members, S)
        cuts = np.flatnonzero(np.r_[True, son[nodes][1:] != son[nodes][:-1]])  # each set's first node
        D = C[np.ix_(nodes, nodes)]
        D = np.where(np.isfinite(D), D, np.finfo(np.float64).max / (4 * len(nodes) ** 2))
        Dset = np.minimum.reduceat(np.minimum.reduceat(D, cuts, axis=0), cuts, axis=1)  # (|S|, |S|)
        np.fill_diagonal(Dset, 0.0)
        reps[g] = S[int(np.argmin((Dset + Dset.T).sum(axis=1)))]
    return reps


def nodes_of(members: list[np.ndarray], sets: np.ndarray) -> np.ndarray:
    """The node ids of ``sets``, set by set."""
    return np.concatenate([members[s] for s in sets])


def path_instance(inst: GTSPInstance, nodes: np.ndarray, enter: np.ndarray, leave: np.ndarray) -> GTSPInstance:
    """The closed GTSP whose tours are the open paths over the sets of ``nodes`` (all their
    nodes, :func:`nodes_of`): an entry node ``in`` with edges ``enter`` (per node; 0 = free,
    inf = not allowed, else the cost of arriving there from a fixed predecessor) and an exit
    node ``out`` with ``leave``, joined by out → in. Sub-instance node i is ``nodes[i]``."""
    k = len(nodes)
    M = np.full((k + 2, k + 2), np.inf)
    M[:k, :k] = inst.cost[np.ix_(nodes, nodes)]
    M[k, :k] = enter
    M[:k, k + 1] = leave
    M[k + 1, k] = 0.0
    np.fill_diagonal(M, 0.0)
    sets, son = np.unique(inst.set_of_node[nodes], return_inverse=True)
    son = np.concatenate([son, [len(sets), len(sets) + 1]])
    return GTSPInstance(set_of_node=son, cost=M, name=f"{inst.name}/window")


def path_from_tour(tour: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """The window's path (instance node ids) from a tour of :func:`path_instance`."""
    k = len(nodes)
    t = np.asarray(tour, dtype=np.int64)
    i = int(np.flatnonzero(t == k)[0])
    t = np.concatenate([t[i:], t[:i]])
    if t[-1] != k + 1:
        raise VerificationError("windowed GTSP: a window's tour does not end at its exit node")
    return nodes[t[1:-1]]


def fixed(nodes: np.ndarray, node: int | None) -> np.ndarray:
    """Entry/exit costs that allow only ``node`` (None: every node, free)."""
    if node is None:
        return np.zeros(len(nodes))
    return np.where(nodes == node, 0.0, np.inf)


def cut_windows(inst: GTSPInstance, coarse: np.ndarray, weight: np.ndarray, window_sets: int) -> list[tuple[int, int]]:
    """Cut the coarse tour (positions 0..L−1, ``weight[i]`` sets each) into windows [a, b) of at
    most ``window_sets`` sets, each cut at the dearest coarse step among the positions that
    leave at least half a window before it (a single position heavier than a window is one)."""
    C = inst.cost
    L = len(coarse)
    step = np.append(C[coarse[:-1], coarse[1:]], np.inf)  # step[i]: coarse i → i+1
    out: list[tuple[int, int]] = []
    a = 0
    while a < L:
        cum = np.cumsum(weight[a:])
        if cum[-1] <= window_sets:
            out.append((a, L))
            break
        fits = np.flatnonzero(cum <= window_sets)
        if len(fits) == 0:  # one position is already a window
            out.append((a, a + 1))
            a += 1
            continue
        cand = fits[cum[fits] >= window_sets / 2]
        if len(cand) == 0:
            cand = fits[-1:]
        b = a + int(cand[np.argmax(step[a + cand])]) + 1  # argmax: the first of equal steps
        out.append((a, b))
        a = b
    return out


def crossing(inst: GTSPInstance, U: np.ndarray, V: np.ndarray, a: int, b: int) -> tuple[int, int]:
    """The node pair (u ∈ U, v ∈ V) where the tour leaves one window for the next: the least
    C[a, u] + C[u, v] + C[v, b], i.e. the cheapest crossing near the coarse tour's own a → b
    (a lift-off a → b itself when a, b are its hub ends; ties: the first in U, then V)."""
    C = inst.cost
    score = C[a, U][:, None] + C[np.ix_(U, V)] + C[V, b][None, :]
    i, j = np.unravel_index(int(np.argmin(score)), score.shape)
    return int(U[i]), int(V[j])


def best_nodes(inst: GTSPInstance, set_order: np.ndarray, members: list[np.ndarray]) -> np.ndarray:
    """The cheapest nodes for a fixed order of the sets (exact layered DP; open or closed)."""
    C = inst.cost
    if not inst.open_path:
        cf = closed_form(inst)
        return best_nodes_for_order(cf.W, set_order, cf.members)[0]
    layers = [members[s] for s in set_order]
    D = np.zeros(len(layers[0]))
    back = []
    for prev, nxt in zip(layers[:-1], layers[1:]):
        T = D[:, None] + C[np.ix_(prev, nxt)]
        back.append(np.argmin(T, axis=0))
        D = T[back[-1], np.arange(len(nxt))]
    j = int(np.argmin(D))
    idx = [j]
    for arg in reversed(back):
        idx.append(int(arg[idx[-1]]))
    idx.reverse()
    return np.array([layers[i][k] for i, k in enumerate(idx)], dtype=np.int64)


def solve_windowed(inst: GTSPInstance, backend: str, opts: dict[str, Any], window_sets: int, seam_sets: int,
                   mapper: Mapper) -> tuple[np.ndarray, WindowStats]:
    """The tour's nodes and what was done (module doc). ``mapper(fn, items, desc)`` is an
    ordered map (``StageContext.map``); the tour does not depend on how it runs."""
    st = WindowStats()
    m = inst.n_sets
    members = inst.sets()
    if len(inst.set_group) == 0 or m <= window_sets:
        return solve_sub((inst, backend, opts)), st
    son = inst.set_of_node
    group = group_ids(inst)
    reps = representatives(inst, group, members)

    # 1. the coarse tour
    coarse_sets = np.unique(np.concatenate([reps, son[inst.hub_nodes]]))
    st.coarse_sets = len(coarse_sets)
    nodes = nodes_of(members, coarse_sets)
    free = np.zeros(len(nodes))
    coarse = path_from_tour(solve_sub((path_instance(inst, nodes, free, free), backend, opts)), nodes)
    st.coarse_cost = float(inst.cost[coarse[:-1], coarse[1:]].sum())

    # 2. windows: each set at its own coarse position, or at its group's representative's
    pos_of_set = np.full(m, -1, dtype=np.int64)
    pos_of_set[son[coarse]] = np.arange(len(coarse))
    rest = pos_of_set < 0
    pos_of_set[rest] = pos_of_set[reps[group[rest]]]
    weight = np.bincount(pos_of_set, minlength=len(coarse))
    cuts = cut_windows(inst, coarse, weight, window_sets)
    win_of_pos = np.repeat(np.arange(len(cuts)), [b - a for a, b in cuts])
    wsets = [np.flatnonzero(win_of_pos[pos_of_set] == w) for w in range(len(cuts))]
    first: list[int | None] = [None] * len(cuts)
    last: list[int | None] = [None] * len(cuts)
    for w in range(len(cuts) - 1):
        U = nodes_of(members, wsets[w])
        if first[w] is not None:
            U = np.array([first[w]]) if len(wsets[w]) == 1 else U[son[U] != son[first[w]]]
        V = nodes_of(members, wsets[w + 1])
        b0 = cuts[w][1]
        last[w], first[w + 1] = crossing(inst, U, V, int(coarse[b0 - 1]), int(coarse[b0]))
    jobs, wnodes = [], []
    for w, S in enumerate(wsets):
        nodes = nodes_of(members, S)
        jobs.append((path_instance(inst, nodes, fixed(nodes, first[w]), fixed(nodes, last[w])), backend, opts))
        wnodes.append(nodes)
    st.windows = [len(S) for S in wsets]
    tours = mapper(solve_sub, jobs, f"{len(jobs)} windows of ≤ {window_sets} sets")
    parts = [path_from_tour(t, nodes) for t, nodes in zip(tours, wnodes)]
    tour = np.concatenate(parts)
    st.cost_windows = tour_cost(inst, tour)

    # 3. seams: disjoint, each between its fixed neighbours, kept when cheaper
    bounds = np.cumsum([len(p) for p in parts])
    seams = []
    for w in range(len(parts) - 1):
        h = min(seam_sets, (len(parts[w]) - 1) // 2, (len(parts[w + 1]) - 1) // 2)  # no anchor in a seam
        if h >= 1:
            seams.append((int(bounds[w]) - h, int(bounds[w]) + h))
    jobs, snodes = [], []
    C = inst.cost
    for lo, hi in seams:
        nodes = nodes_of(members, np.sort(son[tour[lo:hi]]))
        enter = C[tour[lo - 1], nodes] if lo > 0 else np.zeros(len(nodes))
        leave = C[nodes, tour[hi]] if hi < len(tour) else np.zeros(len(nodes))
        jobs.append((path_instance(inst, nodes, enter, leave), backend, opts))
        snodes.append(nodes)
    st.seams = len(seams)
    if jobs:
        for (lo, hi), t, nodes in zip(seams, mapper(solve_sub, jobs, f"{len(jobs)} seams"), snodes):
            new = tour.copy()
            new[lo:hi] = path_from_tour(t, nodes)
            if tour_cost(inst, new) < tour_cost(inst, tour):
                tour = new
                st.seams_improved += 1

    # 4. the exact node choice for this set order
    tour2 = best_nodes(inst, son[tour], members)
    if tour_cost(inst, tour2) < tour_cost(inst, tour):
        tour = tour2
    st.cost = tour_cost(inst, tour)
    return tour, st


def backend_options(stage: Any) -> tuple[str, dict[str, Any]]:
    """(backend name, options) of an inner GTSP stage, for :func:`solve_sub`."""
    return stage.name, dataclasses.asdict(stage.params)


