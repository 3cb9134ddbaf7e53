"""Port types of the gtsp family: a GTSP instance and a GTSP tour.

A GTSP (generalized travelling salesman problem) has nodes partitioned into sets; a
tour visits exactly one node of every set. Costs are asymmetric; ``np.inf`` marks a
forbidden edge (arrays hold inf fine; only JSON fields cannot).

Dense vs sparse: both backends index a dense (n, n) matrix (LKH reads a FULL_MATRIX,
GLNS gathers rows/columns), so the artifact stores the dense matrix. Large, sparse
instances are *built* from an edge list with :meth:`GTSPInstance.from_edges`, where every
edge not listed gets ``missing_cost`` (``np.inf`` = forbidden, or a finite constant such
as the paper's case-(D)/(H) weight B_3). How backends see forbidden edges:

* ``glns`` replaces inf by a finite penalty larger than any tour of finite edges
  (so a tour with a forbidden edge is never preferred to one without);
* ``lkh_noon_bean`` gives forbidden arcs the largest integer of its budget
  (see ``propcover.plugins.gtsp.scaling``).
Both recompute the tour cost on the original float matrix; a tour that still uses a
forbidden edge is refused (``InputError``), never returned.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from propcover.core.artifacts import artifact
from propcover.core.errors import InputError


@artifact("gtsp_instance")
@dataclass
class GTSPInstance:
    """Nodes 0..n-1, ``set_of_node[i]`` in 0..m-1, ``cost[i, j]`` of edge i→j (inf = forbidden).

    ``open_path``: solve for a Hamiltonian *path* over the sets instead of a tour (the
    paper adds a dummy node with zero-cost edges to and from every node, solves the tour
    and removes the dummy; the backends do exactly that). Intra-set edges and the
    diagonal are never used.

    Two optional hints for ``gtsp/windowed`` (every other backend ignores them, and so does
    the GTSPLIB file): ``set_group`` (m,) puts sets that belong together (the LL-GTSP's
    clusters) in one group, whose representative stands for it on the coarse level;
    ``hub_nodes`` are nodes the coarse level keeps with their sets (the ends of the planned
    lift-offs, the only cheap ways between surface pieces). Empty = no hint.
    """

    set_of_node: np.ndarray  # (n,) int64, set id per node, every id in 0..m-1 used
    cost: np.ndarray  # (n, n) float64, asymmetric, np.inf = forbidden edge
    open_path: bool = False
    name: str = ""
    comment: str = ""
    set_group: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # (m,) or (0,)
    hub_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # (h,) node ids

    def __post_init__(self) -> None:
        self.set_of_node = np.ascontiguousarray(self.set_of_node, dtype=np.int64)
        self.cost = np.ascontiguousarray(self.cost, dtype=np.float64)
        self.open_path = bool(self.open_path)
        self.set_group = np.ascontiguousarray(self.set_group, dtype=np.int64).reshape(-1)
        self.hub_nodes = np.ascontiguousarray(self.hub_nodes, dtype=np.int64).reshape(-1)
        n = self.set_of_node.shape[0]
        if self.set_of_node.ndim != 1 or n < 1:
            raise InputError(f"GTSP instance {self.name!r}: set_of_node must be a non-empty 1-D array, "
                             f"got shape {self.set_of_node.shape}")
        if self.cost.shape != (n, n):
            raise InputError(f"GTSP instance {self.name!r}: cost has shape {self.cost.shape}, "
                             f"expected ({n}, {n}) for {n} nodes")
        if np.isnan(self.cost).any():
            i, j = np.argwhere(np.isnan(self.cost))[0]
            raise InputError(f"GTSP instance {self.name!r}: cost[{i}, {j}] is NaN (use inf for a forbidden edge)")
        if np.isneginf(self.cost).any():
            i, j = np.argwhere(np.isneginf(self.cost))[0]
            raise InputError(f"GTSP instance {self.name!r}: cost[{i}, {j}] is -inf")
        ids = np.unique(self.set_of_node)
        if ids[0] != 0 or ids[-1] != len(ids) - 1:
            raise InputError(f"GTSP instance {self.name!r}: set ids must be 0..m-1 with every id used, "
                             f"got {len(ids)} distinct ids from {ids[0]} to {ids[-1]}")
        if len(self.set_group) not in (0, len(ids)):
            raise InputError(f"GTSP instance {self.name!r}: set_group has {len(self.set_group)} entries for "
                             f"{len(ids)} sets (one per set, or none)")
        if ((self.hub_nodes < 0) | (self.hub_nodes >= n)).any():
            raise InputError(f"GTSP instance {self.name!r}: hub_nodes name nodes outside 0..{n - 1}")

    # -- derived views ---------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return int(self.set_of_node.shape[0])

    @property
    def n_sets(self) -> int:
        return int(self.set_of_node.max()) + 1

    def sets(self) -> list[np.ndarray]:
        """Members of each set, ascending node ids."""
        order = np.argsort(self.set_of_node, kind="stable")
        bounds = np.searchsorted(self.set_of_node[order], np.arange(self.n_sets + 1))
        return [order[bounds[s]:bounds[s + 1]] for s in range(self.n_sets)]

    # -- constructors ----------------------------------------------------------------
    @classmethod
    def from_sets(cls, sets: list[list[int]] | list[np.ndarray], cost: np.ndarray, open_path: bool = False,
                  name: str = "", comment: str = "") -> GTSPInstance:
        """Build from a list of node-id lists (each node in exactly one set)."""
        n = np.asarray(cost).shape[0]
        son = np.full(n, -1, dtype=np.int64)
        for s, members in enumerate(sets):
            for v in np.asarray(members, dtype=np.int64):
                if not 0 <= v < n:
                    raise InputError(f"set {s}: node {v} is outside 0..{n - 1}")
                if son[v] >= 0:
                    raise InputError(f"node {v} is in two sets ({son[v]} and {s})")
                son[v] = s
        if (son < 0).any():
            raise InputError(f"node {int(np.argmax(son < 0))} is in no set")
        return cls(set_of_node=son, cost=np.asarray(cost, dtype=np.float64), open_path=open_path,
                   name=name, comment=comment)

    @classmethod
    def from_edges(cls, set_of_node: np.ndarray, tails: np.ndarray, heads: np.ndarray, weights: np.ndarray,
                   missing_cost: float = np.inf, open_path: bool = False, name: str = "",
                   comment: str = "") -> GTSPInstance:
        """Sparse form: edges (tails[k] → heads[k], weights[k]); every other edge costs ``missing_cost``.

        ``missing_cost = inf`` forbids unlisted edges; a finite value (e.g. the paper's B_3)
        keeps them as a uniform expensive class. Duplicate edges keep the smallest weight.
        """
        son = np.asarray(set_of_node, dtype=np.int64)
        n = son.shape[0]
        t = np.asarray(tails, dtype=np.int64)
        h = np.asarray(heads, dtype=np.int64)
        w = np.asarray(weights, dtype=np.float64)
        if not (t.shape == h.shape == w.shape) or t.ndim != 1:
            raise InputError(f"from_edges: tails, heads and weights must be 1-D of one length, got "
                             f"{t.shape}, {h.shape}, {w.shape}")
        bad = (t < 0) | (t >= n) | (h < 0) | (h >= n)
        if bad.any():
            k = int(np.argmax(bad))
            raise InputError(f"from_edges: edge {k} ({t[k]} → {h[k]}) names a node outside 0..{n - 1}")
        cost = np.full((n, n), float(missing_cost))
        np.fill_diagonal(cost, 0.0)
        cost[t, h] = np.inf  # so that minimum.at keeps the smallest duplicate
        np.minimum.at(cost, (t, h), w)
        return cls(set_of_node=son, cost=cost, open_path=open_path, name=name, comment=comment)


@artifact("gtsp_tour")
@dataclass
class GTSPTour:
    """A solution: ``nodes`` in visiting order, one per set, 0-based.

    For a closed tour the edge nodes[-1] → nodes[0] is part of ``cost``; for an open path
    (``open_path``) it is not. Wall-clock time is deliberately *not* stored here (it would
    make the artifact non-deterministic): see ``SolveResult.seconds``.
    """

    nodes: np.ndarray  # (m,) int64
    cost: float
    backend: str
    open_path: bool = False
    instance: str = ""  # the instance's name ("hl", "ll"): names the exported file

    def __post_init__(self) -> None:
        self.nodes = np.ascontiguousarray(self.nodes, dtype=np.int64)
        self.cost = float(self.cost)
        self.open_path = bool(self.open_path)


def tour_cost(instance: GTSPInstance, nodes: np.ndarray) -> float:
    """Cost of visiting ``nodes`` in order on the instance's float costs (closed unless open_path)."""
    nodes = np.asarray(nodes, dtype=np.int64)
    if len(nodes) < 2:
        return 0.0
    c = instance.cost[nodes[:-1], nodes[1:]].sum()
    if not instance.open_path:
        c += instance.cost[nodes[-1], nodes[0]]
    return float(c)


def check_tour(instance: GTSPInstance, nodes: np.ndarray) -> list[str]:
    """Independent feasibility check; returns the problems found (empty list = a valid tour).

    Valid: every entry a node id, exactly one node of every set, no forbidden edge.
    """
    problems: list[str] = []
    nodes = np.asarray(nodes)
    if nodes.ndim != 1:
        return [f"tour has shape {nodes.shape}, expected 1-D"]
    if not np.issubdtype(nodes.dtype, np.integer):
        return [f"tour has dtype {nodes.dtype}, expected integers"]
    n, m = instance.n_nodes, instance.n_sets
    if ((nodes < 0) | (nodes >= n)).any():
        return [f"tour names nodes outside 0..{n - 1}: {sorted(set(nodes[(nodes < 0) | (nodes >= n)].tolist()))}"]
    if len(nodes) != m:
        problems.append(f"tour has {len(nodes)} nodes for {m} sets")
    counts = np.bincount(instance.set_of_node[nodes], minlength=m)
    if (counts == 0).any():
        problems.append(f"sets not visited: {np.flatnonzero(counts == 0).tolist()}")
    if (counts > 1).any():
        problems.append(f"sets visited more than once: {np.flatnonzero(counts > 1).tolist()}")
    if len(nodes) >= 2:
        tails, heads = nodes[:-1], nodes[1:]
        if not instance.open_path:
            tails, heads = np.append(tails, nodes[-1]), np.append(heads, nodes[0])
        forb = ~np.isfinite(instance.cost[tails, heads])
        if forb.any():
            k = int(np.argmax(forb))
            problems.append(f"tour uses forbidden edge {int(tails[k])} → {int(heads[k])}")
    return problems
