"""Turn-aware LL-GTSP: a direction-expanded instance (ours, #27; ``ll_graph.turn_cost``).

Eq. (7)'s costs see edges one at a time, so the isoline term β|Δφ| keeps the tour on the
rows but not straight along them: nothing stops it from zig-zagging between two rows or
doubling back. Turns are a property of two consecutive edges. The standard reduction of
such angular costs to a (G)TSP (the angular-metric TSP) splits every node into heading
copies: LL node u becomes K nodes (u, k), one per heading h_k(u) in the tangent plane of
its point, all in the point's GTSP set. A surface edge (classes E, F, T) from (u, k) to
(v, m) pays, on top of its eq. (7) cost,

    γ · ( f(∠(h_k(u), e_uv)) + f(∠(e_uv, h_m(v))) ),   f(θ) = max(0, θ − θ_0) / (π − θ_0),

with e_uv the direction from p_u to p_v: a tour passing a point with heading h pays for how
far its incoming and outgoing edges turn away from h, so going straight through costs 0
and a reversal the most. Lift-off edges (G, H) pay nothing (the tool leaves the surface).
The headings are ±t and ±g for K = 4, with g the surface gradient of φ at the point (least
squares over its E_c neighbours) and t = n × g the isoline tangent; K > 4 adds evenly
spaced headings between them. The tiers of eq. (7) are kept (``assemble_weights`` over the
expanded classes), so lift-offs are still minimised first.

``f_tier = false`` prices F edges in the E tier (W = ℓ_S + Δφ instead of B_1 + ℓ_S + Δφ):
both are contact moves, and with the tier an F edge costs more than any number of E
edges, so a tour takes a long detour of E edges (with its turns) rather than one F edge
along its row. Measured offline on the LL instances of Test 1a (docs/stages/ll_graph.md).

The tour's node ids are expanded ids: LL node = id // K (``LLGraph.heading_copies``).
"""
from __future__ import annotations

import numpy as np

from propcover.motion.classes import LINEAR, NONE, PIECEWISE, TRANSIT, assemble_weights


def heading_vectors(points: np.ndarray, normals: np.ndarray, phi: np.ndarray, edges: np.ndarray,
                    K: int) -> np.ndarray:
    """Headings (n_points, K, 3): unit tangent vectors at angles 2πk/K from the isoline tangent t
    toward the φ gradient g (k = 0: t, K/4: g, ...); a point whose φ has no gradient over its
    neighbours (φ constant, no neighbours) takes a fixed tangent basis of its normal."""
    P, N = np.asarray(points, float), np.asarray(normals, float)
    N = N / np.linalg.norm(N, axis=1, keepdims=True)
    n = len(P)
    nb: list[list[int]] = [[] for _ in range(n)]
    for a, b in np.asarray(edges, dtype=np.int64).reshape(-1, 2).tolist():
        nb[a].append(b)
        nb[b].append(a)
    G = np.zeros((n, 3))
    for i in range(n):
        if not nb[i]:
            continue
        J = np.array(nb[i])
        D = P[J] - P[i]
        D -= (D @ N[i])[:, None] * N[i]
        G[i] = np.linalg.lstsq(D, phi[J] - phi[i], rcond=None)[0]
    G -= np.einsum("ij,ij->i", G, N)[:, None] * N
    norm = np.linalg.norm(G, axis=1)
    flat = norm < 1e-12
    if flat.any():  # any tangent direction: the normal × the world axis least aligned with it
        axis = np.eye(3)[np.argmin(np.abs(N[flat]), axis=1)]
        G[flat] = np.cross(N[flat], axis)
        norm[flat] = np.linalg.norm(G[flat], axis=1)
    G /= norm[:, None]
    T = np.cross(N, G)
    a = 2.0 * np.pi * np.arange(K) / K
    return np.cos(a)[None, :, None] * T[:, None, :] + np.sin(a)[None, :, None] * G[:, None, :]


def turn_deviation(cos: np.ndarray, free_deg: float) -> np.ndarray:
    """f(θ) = max(0, θ − θ_0) / (π − θ_0) of cos θ: 0 up to θ_0 = ``free_deg``, 1 for a reversal."""
    th0 = np.radians(free_deg)
    return np.maximum(0.0, np.arccos(np.clip(cos, -1.0, 1.0)) - th0) / (np.pi - th0)


def expanded_weights(n_groups: int, klass: np.ndarray, base: np.ndarray, node_xyz: np.ndarray,
                     node_headings: np.ndarray, gamma: float, free_deg: float, eps: float,
                     f_tier: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(W (M·K, M·K), B) of the direction-expanded instance: node (u, k) has id u·K + k.

    ``n_groups`` bounds the edges of a tour (for the tiers, as in ``assemble_weights``);
    ``klass``/``base`` (M, M) are eq. (7)'s classes and base costs, ``node_xyz`` (M, 3) the
    points of the nodes, ``node_headings`` (M, K, 3) their headings (see the module doc)."""
    M, K = node_headings.shape[:2]
    E = node_xyz[None, :, :] - node_xyz[:, None, :]  # e_uv, (M, M, 3)
    L = np.linalg.norm(E, axis=2, keepdims=True)
    E = np.where(L > 0, E / np.maximum(L, 1e-12), 0.0)
    dev_out = turn_deviation(np.einsum("ukx,uvx->ukv", node_headings, E), free_deg)  # h_k(u) vs e_uv
    dev_in = turn_deviation(np.einsum("uvx,vmx->uvm", E, node_headings), free_deg)  # e_uv vs h_m(v)
    surface = (klass == LINEAR) | (klass == PIECEWISE) | (klass == TRANSIT)
    tier = tier_classes(klass, f_tier)
    kx = np.empty((M * K, M * K), dtype=klass.dtype)
    bx = np.empty((M * K, M * K))
    for k in range(K):
        for m in range(K):
            kx[k::K, m::K] = tier
            bx[k::K, m::K] = np.where(surface, base + gamma * (dev_out[:, k, :] + dev_in[:, :, m]), base)
    same = np.repeat(np.arange(M), K)
    kx[same[:, None] == same[None, :]] = NONE  # the copies of one node: one set, never consecutive
    return assemble_weights(n_groups, kx, bx, eps)


def plain_weights(n_groups: int, klass: np.ndarray, base: np.ndarray, eps: float,
                  f_tier: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(W, B) of eq. (7) without heading copies, F in its own tier or (``f_tier`` false) in E's."""
    return assemble_weights(n_groups, tier_classes(klass, f_tier), base, eps)


def tier_classes(klass: np.ndarray, f_tier: bool) -> np.ndarray:
    """The classes that set the weight tiers: ``klass``, or with F (not T) in the E tier."""
    return klass if f_tier else np.where(klass == PIECEWISE, LINEAR, klass).astype(klass.dtype)
