"""GLNS-style adaptive large neighbourhood search for the GTSP (after Smith & Imeson 2017).

One iteration: remove k sets from the current tour (random / worst / segment removal),
re-insert them one at a time choosing the set by cheapest / nearest / farthest / random
insertion and, for that set, the node *and* position of least insertion cost (the "one
node per set" choice), optionally with noise; then re-optimise the node of every set for
the new set order exactly (shortest cycle through the layered graph, a DP over the set
order) and, for promising candidates, polish: move-opt (one set out, back in at its best
edge with its best node), or-opt (runs of 1–3 sets moved, nodes fixed) and asymmetric
2-opt (segment reversal, costs from prefix sums), alternating with the node DP until
nothing improves. Simulated-annealing acceptance with the temperature in units of the
tour's average edge cost, restarted per trial (cold trials from a random tour, warm ones
from the best); removal/insertion weights adapt to how often each produced a new best /
an improvement / an accepted candidate. All randomness comes from one numpy Generator
seeded with the ``seed`` option.

Termination: the iteration budgets decide (``max_iterations``, ``stall_iterations``: counts,
so a run is a function of the instance and the options). ``safety_time_s`` is a safety
net only: if it fires, the search raises ``SafetyTimeExceeded`` instead of returning a
tour that depends on the machine's load (the pipeline stage uses this). ``time_limit_s``
is an *anytime* stop for standalone solving (``propcover gtsp solve``, bench/): it returns
the best tour so far, which then depends on timing; the stage never sets it.

Vectorised with numpy: nodes are relabelled so that each set is a contiguous range (the
DP reads cost blocks as views); insertion costs of all removed nodes at all tour edges are
one (E, R) array updated by two rows per insertion with incremental column minima; the
local searches score all moves of a kind in one (m, m) or (m, N) array per round. numba
is not installed here, so there is no compiled path.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from propcover.core.budget import SafetyClock
from propcover.plugins.gtsp.common import Closed, best_nodes_for_order, cycle_cost

REMOVALS = ("random", "worst", "segment")
INSERTIONS = (("cheapest", 0.0), ("cheapest", 1.0), ("nearest", 0.0), ("farthest", 0.0),
              ("random", 0.0), ("random", 1.0))


@dataclass
class GLNSOptions:
    """Search settings (see :mod:`propcover.plugins.gtsp.stages` for the config form)."""

    seed: int = 0
    max_iterations: int = 0  # 0 = auto: 400 · number of sets
    stall_iterations: int = 0  # stop after this many iterations without a new best; 0 = auto: max(100 · sets, 6 trials)
    time_limit_s: float | None = None  # anytime stop (standalone use only): the result then depends on timing
    safety_time_s: float | None = None  # safety net: reaching it raises SafetyTimeExceeded
    clock: str = "wall"  # what both limits measure: "wall" (perf_counter) or "cpu" (process_time)
    max_removal_fraction: float = 0.3
    max_removals: int = 50
    trial_iterations_per_set: int = 30  # a trial anneals over this many iterations per set (≥ 150)
    temperature_start: float = 0.15  # cost increase accepted with probability 1/e at a trial's start,
    temperature_end: float = 1e-4  # in units of the current tour's average edge cost
    local_search_gap: float = 0.05  # run move-opt on trials within this relative gap of the best
    segment_iterations: int = 100  # adaptive-weight update period
    reaction: float = 0.2
    noise: float = 0.5  # insertion noise amplitude, as a fraction of the median edge cost


@dataclass
class GLNSStats:
    iterations: int = 0
    trials: int = 0
    improvements: int = 0
    stopped_by: str = ""
    removal_weights: dict = field(default_factory=dict)
    insertion_weights: dict = field(default_factory=dict)


def _exact_small(cf: Closed) -> np.ndarray:
    """m ≤ 4 sets: try every cyclic set order (fixing the first) with the exact node DP."""
    m = cf.n_sets
    best, best_c = None, math.inf
    for perm in itertools.permutations(range(1, m)):
        nodes, c = best_nodes_for_order(cf.W, np.array((0,) + perm), cf.members)
        if best is None or c < best_c - 1e-12 * max(1.0, abs(best_c)):
            best, best_c = nodes, c
    return best


class _Search:
    """The search state. Works on nodes relabelled so that every set is a contiguous range:
    then the node DP reads the cost blocks between consecutive sets as array *views*."""

    def __init__(self, cf: Closed, opts: GLNSOptions) -> None:
        self.cf, self.o = cf, opts
        self.perm = np.concatenate(cf.members)  # local id -> node of cf
        self.inv = np.empty_like(self.perm)
        self.inv[self.perm] = np.arange(len(self.perm))
        self.W = np.ascontiguousarray(cf.W[np.ix_(self.perm, self.perm)])
        self.WT = np.ascontiguousarray(self.W.T)
        sizes = np.array([len(x) for x in cf.members])
        self.bounds = np.concatenate([[0], np.cumsum(sizes)])
        self.son = np.repeat(np.arange(len(sizes)), sizes)
        self.members = [np.arange(self.bounds[i], self.bounds[i + 1]) for i in range(len(sizes))]
        self.m = cf.n_sets
        self.rng = np.random.default_rng(opts.seed)
        self.eps = 1e-12 * float(np.abs(cf.W).max() + 1.0)
        self.all_nodes = np.arange(len(self.perm))
        self.set_starts = self.bounds[:-1]

    def to_local(self, nodes: np.ndarray) -> np.ndarray:
        return self.inv[np.asarray(nodes, dtype=np.int64)]

    def to_global(self, nodes: np.ndarray) -> np.ndarray:
        return self.perm[nodes]

    # -- removal ------------------------------------------------------------------
    def remove(self, seq: np.ndarray, k: int, mode: str) -> tuple[np.ndarray, np.ndarray]:
        m, rng, W = len(seq), self.rng, self.W
        if mode == "random":
            pos = rng.choice(m, size=k, replace=False)
        elif mode == "segment":
            pos = (int(rng.integers(m)) + np.arange(k)) % m
        else:  # worst: large removal saving first, randomised (GLNS-style power bias)
            prv, nxt = np.roll(seq, 1), np.roll(seq, -1)
            saving = W[prv, seq] + W[seq, nxt] - W[prv, nxt]
            cand = list(np.argsort(-saving, kind="stable"))
            pos = np.array([cand.pop(int(len(cand) * rng.random() ** 4)) for _ in range(k)])
        keep = np.ones(m, dtype=bool)
        keep[pos] = False
        return seq[keep], self.son[seq[pos]]

    # -- insertion ----------------------------------------------------------------
    def insert(self, seq: np.ndarray, sets: np.ndarray, mode: str, noise: float) -> np.ndarray:
        W, rng = self.W, self.rng
        K = len(sets)
        R = np.concatenate([self.members[s] for s in sets])
        sizes = np.array([len(self.members[s]) for s in sets])
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        E = len(seq)
        cap = E + K
        ea = np.empty(cap, dtype=np.int64)
        eb = np.empty(cap, dtype=np.int64)
        ea[:E], eb[:E] = seq, np.roll(seq, -1)
        D = np.empty((cap, len(R)))
        D[:E] = W[seq][:, R] + self.WT[eb[:E]][:, R] - W[ea[:E], eb[:E]][:, None]
        colarg = D[:E].argmin(axis=0)  # best edge per removed node, kept up to date incrementally
        colmin = D[colarg, np.arange(len(R))]
        active = np.ones(K, dtype=bool)
        dist = None
        if mode in ("nearest", "farthest"):
            dist = np.minimum(W[seq][:, R].min(axis=0), self.WT[seq][:, R].min(axis=0))
        perm = rng.permutation(K)
        amp = 0.0
        if noise > 0:
            amp = noise * self.o.noise * float(np.median(np.abs(W[seq, np.roll(seq, -1)])))
        for step in range(K):
            if mode == "random" or K - step == 1:
                g = int(perm[step]) if mode == "random" else int(np.flatnonzero(active)[0])
            elif mode == "cheapest":
                val = np.minimum.reduceat(colmin, starts)
                val[~active] = np.inf
                g = int(np.argmin(val))
            else:
                val = np.minimum.reduceat(dist, starts)
                if mode == "nearest":
                    val[~active] = np.inf
                    g = int(np.argmin(val))
                else:
                    val[~active] = -np.inf
                    g = int(np.argmax(val))
            c0, c1 = starts[g], starts[g] + sizes[g]
            if amp > 0:
                sub = D[:E, c0:c1] + amp * rng.random((E, c1 - c0))
                e, c = np.unravel_index(int(np.argmin(sub)), sub.shape)
            else:
                c = int(np.argmin(colmin[c0:c1]))
                e = int(colarg[c0 + c])
            v, a, b = int(R[c0 + c]), int(ea[e]), int(eb[e])
            D[e] = W[a, R] + W[R, v] - W[a, v]
            D[E] = W[v, R] + W[R, b] - W[v, b]
            eb[e] = v
            ea[E], eb[E] = v, b
            E += 1
            active[g] = False
            stale = np.flatnonzero(colarg == e)  # their best edge was split: recompute those columns
            if stale.size:
                sub_arg = D[:E, stale].argmin(axis=0)
                colarg[stale] = sub_arg
                colmin[stale] = D[sub_arg, stale]
            for row in (e, E - 1):
                better = D[row] < colmin
                colmin[better] = D[row, better]
                colarg[better] = row
            if dist is not None:
                dist = np.minimum(dist, np.minimum(W[v, R], W[R, v]))
        succ = {int(x): int(y) for x, y in zip(ea[:E], eb[:E])}
        out = np.empty(E, dtype=np.int64)
        cur = int(ea[0])
        for i in range(E):
            out[i] = cur
            cur = succ[cur]
        return out

    # -- local improvement --------------------------------------------------------
    def reopt(self, seq: np.ndarray) -> tuple[np.ndarray, float]:
        """Exact node choice for the set order of ``seq`` (layered-graph DP on block views)."""
        W, bd = self.W, self.bounds
        order = self.son[seq]
        m = len(order)
        if m == 1:
            return np.array([bd[order[0]]]), 0.0
        r = int(np.argmin(bd[order + 1] - bd[order]))  # start at the smallest set
        rot = np.concatenate([order[r:], order[:r]])
        lo, hi = bd[rot], bd[rot + 1]
        D = W[lo[0]:hi[0], lo[1]:hi[1]]  # (k0, k1)
        back = []
        for li in range(2, m):
            T = D[:, :, None] + W[lo[li - 1]:hi[li - 1], lo[li]:hi[li]][None, :, :]
            back.append(T.argmin(axis=1))
            D = T.min(axis=1)
        close = D + W[lo[m - 1]:hi[m - 1], lo[0]:hi[0]].T
        j0, jl = np.unravel_index(int(np.argmin(close)), close.shape)
        total = float(close[j0, jl])
        nodes = np.empty(m, dtype=np.int64)
        nodes[0] = lo[0] + j0
        j = int(jl)
        nodes[m - 1] = lo[m - 1] + j
        for li in range(m - 2, 0, -1):
            j = int(back[li - 1][j0, j])
            nodes[li] = lo[li] + j
        return (np.concatenate([nodes[m - r:], nodes[:m - r]]) if r else nodes), total

    def move_opt(self, seq: np.ndarray, max_rounds: int = 1000) -> np.ndarray:
        """Move-opt: take a set out and re-insert it at its cheapest (edge, node), while that helps.

        Each round scores every (node, tour edge) insertion in one (m, N) matrix, keeps
        the best move per set and applies a batch of improving moves that touch disjoint
        nodes (so each one's gain stays exact), on a successor/predecessor linked list.
        """
        W, son = self.W, self.son
        m = len(seq)
        if m < 3:
            return seq
        N = W.shape[0]
        cols = self.all_nodes  # nodes grouped by set
        starts = self.set_starts
        seq = seq.copy()
        for _ in range(max_rounds):
            nxt = np.concatenate([seq[1:], seq[:1]])
            prv = np.concatenate([seq[-1:], seq[:-1]])
            gain = W[prv, seq] + W[seq, nxt] - W[prv, nxt]  # (m,) saving of removing position i
            M = W[seq] + self.WT[nxt] - W[seq, nxt][:, None]  # (m edges, N) insertion cost
            pos = np.empty(self.m, dtype=np.int64)
            pos[son[seq]] = np.arange(m)
            p_col = pos[son[cols]]
            ar = np.arange(len(cols))
            M[p_col, ar] = np.inf  # edges incident to the set's own node do not exist after removal
            M[(p_col - 1) % m, ar] = np.inf
            best_e = M.argmin(axis=0)
            best_c = M[best_e, ar]
            set_best = np.minimum.reduceat(best_c, starts)
            improve = gain[pos] - set_best  # per set
            cand = np.flatnonzero(improve > self.eps)
            if cand.size == 0:
                break
            hit = np.flatnonzero(best_c == set_best[son[cols]])  # first best node of every set
            _, first = np.unique(son[cols[hit]], return_index=True)
            best_j = hit[first]
            succ = np.full(N, -1, dtype=np.int64)
            succ[seq] = nxt
            pred = np.full(N, -1, dtype=np.int64)
            pred[nxt] = seq
            used: set[int] = set()
            for s in cand[np.argsort(-improve[cand], kind="stable")]:
                j = int(best_j[s])
                u, e = int(cols[j]), int(best_e[j])
                i = int(pos[s])
                v, a, b = int(seq[i]), int(seq[e]), int(nxt[e])
                p, n = int(prv[i]), int(nxt[i])
                touched = {p, v, n, a, b}
                if touched & used:
                    continue
                used |= touched
                succ[p], pred[n] = n, p
                succ[a], pred[u] = u, a
                succ[u], pred[b] = b, u
            out = np.empty(m, dtype=np.int64)
            cur = int(succ[seq[0]]) if succ[seq[0]] >= 0 else int(seq[1])
            for k in range(m):
                out[k] = cur
                cur = int(succ[cur])
            seq = out
        return seq

    def or_opt(self, seq: np.ndarray, lengths: tuple[int, ...] = (1, 2, 3), max_rounds: int = 100) -> np.ndarray:
        """Or-opt with the nodes fixed: move a run of 1–3 consecutive sets to another edge.

        Works on the tour-local matrix Wt[i, j] = W[seq[i], seq[j]] (one gather per round,
        then only rolls and slices): all (run start, edge) pairs of one length are scored in
        one (m, m) array and a batch of improving moves touching disjoint nodes is applied.
        """
        m = len(seq)
        for _ in range(max_rounds):
            moved = False
            for L in lengths:
                if m < L + 3:
                    continue
                Wt = self.W[seq[:, None], seq[None, :]]
                idx = np.arange(m)
                last, p, n, nx = (idx + L - 1) % m, idx - 1, (idx + L) % m, (idx + 1) % m
                gain = Wt[p, idx] + Wt[last, n] - Wt[p, n]  # (m,) removing run i..i+L-1
                base = Wt[idx, nx]  # edge e -> e+1
                # ins[i, e] = W[seq[e], run_i first] + W[run_i last, seq[e+1]] - W[seq[e], seq[e+1]]
                ins = Wt.T + np.roll(np.roll(Wt, -(L - 1), axis=0), -1, axis=1) - base[None, :]
                off = (idx[:, None] + np.arange(-1, L)[None, :]) % m  # edges touching the run
                ins[idx[:, None], off] = np.inf
                delta = ins - gain[:, None]
                flat = np.flatnonzero(delta < -self.eps)
                if flat.size == 0:
                    continue
                flat = flat[np.argsort(delta.ravel()[flat], kind="stable")][:64]
                succ = np.empty(self.W.shape[0], dtype=np.int64)
                succ[seq] = seq[nx]
                used: set[int] = set()
                for f in flat:
                    i, e = divmod(int(f), m)
                    run = [int(seq[(i + t) % m]) for t in range(L)]
                    pa, nb = int(seq[p[i]]), int(seq[n[i]])
                    ea, eb = int(seq[e]), int(seq[nx[e]])
                    touched = {pa, nb, ea, eb, *run}
                    if touched & used:
                        continue
                    used |= touched
                    succ[pa] = nb
                    succ[ea] = run[0]
                    succ[run[-1]] = eb
                out = np.empty(m, dtype=np.int64)
                cur = start = int(seq[0])  # or-opt keeps every node in the tour
                for k in range(m):
                    out[k] = cur
                    cur = int(succ[cur])
                assert cur == start, "or-opt broke the tour"
                seq = out
                moved = True
            if not moved:
                break
        return seq

    def two_opt(self, seq: np.ndarray, max_rounds: int = 100) -> np.ndarray:
        """Asymmetric 2-opt with the nodes fixed: reverse a segment (prefix sums give its new cost)."""
        m = len(seq)
        if m < 5:
            return seq
        for _ in range(max_rounds):
            seq = np.roll(seq, -int(self.rng.integers(m)))  # segments across the end get their turn
            Wt = self.W[seq[:, None], seq[None, :]]
            k = np.arange(m - 1)
            e, r = Wt[k, k + 1], Wt[k + 1, k]
            F = np.concatenate([[0.0], np.cumsum(e)])
            R = np.concatenate([[0.0], np.cumsum(r)])
            ii = np.arange(1, m - 1)  # reverse seq[i..j], 1 ≤ i < j ≤ m-2
            I, J = ii[:, None], ii[None, :]
            delta = (Wt[0:m - 2, 1:m - 1] + Wt[1:m - 1, 2:m]  # W[a, s_j] + W[s_i, b]
                     - e[ii - 1][:, None] - e[ii][None, :]  # W[a, s_i], W[s_j, b]
                     + (R[J] - R[I]) - (F[J] - F[I]))
            delta[J <= I] = np.inf
            flat = np.flatnonzero(delta < -self.eps)
            if flat.size == 0:
                break
            flat = flat[np.argsort(delta.ravel()[flat], kind="stable")][:32]
            taken: list[tuple[int, int]] = []
            for f in flat:
                i, j = divmod(int(f), m - 2)
                i, j = i + 1, j + 1
                if any(not (j + 1 < lo - 1 or i - 1 > hi + 1) for lo, hi in taken):
                    continue  # keep reversed ranges and their boundary edges disjoint
                taken.append((i, j))
            seq = seq.copy()
            for i, j in taken:
                seq[i:j + 1] = seq[i:j + 1][::-1]
        return seq

    @staticmethod
    def _same_cycle(a: np.ndarray, b: np.ndarray) -> bool:
        k = int(np.flatnonzero(b == a[0])[0]) if (b == a[0]).any() else -1
        return k >= 0 and np.array_equal(np.roll(b, -k), a)

    def polish(self, seq: np.ndarray, cost: float | None = None) -> tuple[np.ndarray, float]:
        """Alternate exact node DP and move-opt until neither improves (``cost``: seq is DP-optimal)."""
        if cost is None:
            seq, cost = self.reopt(seq)
        while True:
            moved = self.two_opt(self.or_opt(self.move_opt(seq)))
            if len(moved) == len(seq) and self._same_cycle(moved, seq):
                return seq, cost
            s2, c2 = self.reopt(moved)
            if c2 < cost - self.eps:
                seq, cost = s2, c2
            else:
                return seq, cost

    # -- main loop ----------------------------------------------------------------
    def _cold_start(self) -> np.ndarray:
        order = self.rng.permutation(self.m)
        first = self.members[order[0]]
        seq0 = np.array([first[int(self.rng.integers(len(first)))]])
        return self.insert(seq0, order[1:], "random", 1.0)

    def run(self, initial: np.ndarray | None = None) -> tuple[np.ndarray, float, GLNSStats]:
        """Trials of simulated annealing; odd trials restart cold (random tour), even ones warm (best)."""
        o, rng, m = self.o, self.rng, self.m
        stats = GLNSStats()
        now = time.process_time if o.clock == "cpu" else time.perf_counter
        t_start = now()
        safety = SafetyClock(o.safety_time_s, now)
        if m <= 4:
            nodes = _exact_small(self.cf)
            stats.stopped_by = "exact (≤ 4 sets)"
            return nodes, cycle_cost(self.cf.W, nodes), stats
        if initial is None:  # first trial: cheapest insertion in a random set order
            order = rng.permutation(m)
            first = self.members[order[0]]
            initial = self.insert(np.array([first[int(rng.integers(len(first)))]]), order[1:], "cheapest", 0.0)
        else:
            initial = self.to_local(initial)
        cur, cur_c = self.polish(initial)
        best, best_c = cur.copy(), cur_c
        max_it = o.max_iterations or 400 * m
        trial_len = max(150, o.trial_iterations_per_set * m)
        stall = o.stall_iterations or max(100 * m, 6 * trial_len)
        kmax = min(m - 1, max(4, min(o.max_removals, int(o.max_removal_fraction * m))))
        w_r, w_i = np.ones(len(REMOVALS)), np.ones(len(INSERTIONS))
        sc_r, sc_i = np.zeros(len(REMOVALS)), np.zeros(len(INSERTIONS))
        n_r, n_i = np.zeros(len(REMOVALS)), np.zeros(len(INSERTIONS))
        last_best = 0
        trial, trial_start, trial_best_c, trial_last = 0, 0, cur_c, 0
        it = 0
        stats.stopped_by = "max_iterations"
        for it in range(1, max_it + 1):
            if safety.expired():
                raise safety.fail(f"GLNS on {m} sets (seed {o.seed})",
                                  f"max_iterations = {max_it}, stall_iterations = {stall}, at iteration {it}",
                                  "gtsp.safety_time_s")
            if o.time_limit_s is not None and now() - t_start >= o.time_limit_s:
                stats.stopped_by = "time_limit"
                break
            if it - last_best > stall:
                stats.stopped_by = "stall"
                break
            if it - trial_start >= trial_len and it - trial_last > trial_len // 3:
                trial += 1
                trial_start = trial_last = it
                start = self._cold_start() if trial % 2 else best
                cur, cur_c = self.polish(start)
                trial_best_c = cur_c
            frac = min(1.0, (it - trial_start) / trial_len)
            temp = o.temperature_start * (o.temperature_end / o.temperature_start) ** frac
            hr = int(rng.choice(len(REMOVALS), p=w_r / w_r.sum()))
            hi = int(rng.choice(len(INSERTIONS), p=w_i / w_i.sum()))
            k = int(rng.integers(1, kmax + 1))
            part, removed = self.remove(cur, k, REMOVALS[hr])
            mode, noise = INSERTIONS[hi]
            cand = self.insert(part, removed, mode, noise)
            cand, tc = self.reopt(cand)
            if tc < best_c * (1 + o.local_search_gap) + self.eps or tc < cur_c:
                cand, tc = self.polish(cand, tc)
            score = 0.0
            if tc < best_c - self.eps:
                best, best_c, last_best = cand.copy(), tc, it
                stats.improvements += 1
                score = 3.0
            if tc < trial_best_c - self.eps:
                trial_best_c, trial_last = tc, it
            if tc < cur_c - self.eps:
                cur, cur_c = cand, tc
                score = max(score, 2.0)
            else:
                rel = (tc - cur_c) / max(abs(cur_c) / m, self.eps)  # in average edge costs
                if rng.random() < math.exp(-rel / max(temp, 1e-300)):
                    cur, cur_c = cand, tc
                    score = max(score, 1.0)
            sc_r[hr] += score
            sc_i[hi] += score
            n_r[hr] += 1
            n_i[hi] += 1
            if it % o.segment_iterations == 0:
                for w, sc, nn in ((w_r, sc_r, n_r), (w_i, sc_i, n_i)):
                    used = nn > 0
                    w[used] = (1 - o.reaction) * w[used] + o.reaction * sc[used] / nn[used]
                    np.maximum(w, 0.05, out=w)
                    sc[:] = 0
                    nn[:] = 0
        stats.trials = trial + 1
        best, best_c = self.polish(best)
        best = self.to_global(best)
        stats.iterations = it
        stats.removal_weights = {n: round(float(x), 3) for n, x in zip(REMOVALS, w_r)}
        stats.insertion_weights = {f"{a}{'+noise' if b else ''}": round(float(x), 3)
                                   for (a, b), x in zip(INSERTIONS, w_i)}
        return best, best_c, stats


def solve_glns(cf: Closed, opts: GLNSOptions, initial: np.ndarray | None = None) -> tuple[np.ndarray, GLNSStats]:
    """Best closed tour (nodes of ``cf``) found by the adaptive large neighbourhood search."""
    nodes, _, stats = _Search(cf, opts).run(initial)
    return nodes, stats


def improve(cf: Closed, nodes: np.ndarray, seed: int = 0) -> np.ndarray:
    """Local polish only (exact node DP + move-opt until neither helps): used after other backends."""
    s = _Search(cf, GLNSOptions(seed=seed))
    loc = s.to_local(nodes)
    return s.to_global(s.reopt(loc)[0] if cf.n_sets <= 2 else s.polish(loc)[0])


def construct(cf: Closed, seed: int = 0) -> np.ndarray:
    """A quick feasible closed tour: random set order, cheapest insertion, then local polish."""
    if cf.n_sets <= 4:
        return _exact_small(cf)
    s = _Search(cf, GLNSOptions(seed=seed))
    order = s.rng.permutation(cf.n_sets)
    first = s.members[order[0]]
    seq = s.insert(np.array([first[int(s.rng.integers(len(first)))]]), order[1:], "cheapest", 0.0)
    return s.to_global(s.polish(seq)[0])
