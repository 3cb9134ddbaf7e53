"""Backend ``lkh_noon_bean``: the Noon–Bean GTSP → ATSP transformation solved by LKH (elkai).

Noon & Bean (1993): order the nodes of each set in a cycle v_1 → v_2 → … → v_k → v_1.
* intra-set cycle arcs cost 0, every other intra-set arc is forbidden;
* an inter-set arc v → w (w in another set) costs c(succ(v), w) + M.
An optimal ATSP tour enters a set at some node v, runs the zero cycle round to pred(v)
and leaves from there; the arc pred(v) → w then carries c(v, w): the GTSP edge of the
*entry* node. So the GTSP tour is read back from the first node visited in each set.
M must make leaving a set early (visiting it twice) never pay: every tour has m
inter-set arcs when cluster-contiguous and ≥ m+1 otherwise, so with costs shifted to be
≥ 0, M = UB + 1 (UB = integer cost of a known feasible GTSP tour) is enough; a huge M
would waste LKH's integer range (see :mod:`propcover.plugins.gtsp.scaling`).

Termination: LKH stops after ``runs`` × ``max_trials`` trials from ``seed`` (counts, so the
tour is a function of the instance and the options). ``safety_time_s`` is passed to LKH as
TIME_LIMIT only as a safety net: a pass that used that much CPU time raises
``SafetyTimeExceeded``, never returns a time-limited tour. ``time_limit_s`` is an anytime
stop for standalone solving (``propcover gtsp solve``, bench/); the stage never sets it.

LKH is a heuristic: the ATSP tour is validated; if it is not cluster-contiguous the GTSP
tour is repaired (sets in order of first visit, first node of each). Either way the node
of every set is then re-optimised exactly for the set order on the float costs, and (by
default) polished by move-opt, which can only lower the cost.

Warm start (``initial_tour``). Every LKH pass may start from its bound tour: the Noon–Bean
image of the GTSP tour (each set entered at its node, then round its zero cycle), given to
LKH as ``INITIAL_TOUR_FILE``. elkai keeps that file name from one call to the next in a
process (a later call without one fails with "Cannot open tour file", and
``INITIAL_TOUR_FRACTION = 0`` does not restore the cold search), so a warm pass runs LKH in a
fresh child process (:func:`solve_isolated`) and the process's own calls stay cold: the
guide's solves are the same bits with or without warm tours elsewhere in the run.

Re-bounding (``rebound``). The integer scale depends on the upper-bound tour: its cost
sets the clamp (edges dearer than it are forbidden) and the Noon–Bean shift. A first bound
from the construction heuristic may take a case-(H) edge (B_3); then B_3 stays in the range
to be resolved and the contact edges, 0.1 cost units apart, round to one or two integer
steps. So the best tour found becomes the bound of another LKH pass when that makes the
scale at least 2× finer (the measurement behind it: docs/stages/gtsp.md).
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from propcover.core.errors import ConfigError, SafetyTimeExceeded
from propcover.plugins.gtsp.common import Closed, best_nodes_for_order, cycle_cost
from propcover.plugins.gtsp.scaling import Quantized, lkh_budget, quantize


@dataclass
class LKHOptions:
    """LKH settings (names as in LKH's parameter file, lower case)."""

    runs: int = 1
    max_trials: int = 0  # 0 = max(number of ATSP nodes (LKH's default), 100)
    seed: int = 1
    time_limit_s: float | None = None  # LKH TIME_LIMIT, an anytime stop (standalone use only: timing-dependent)
    safety_time_s: float | None = None  # safety net: an LKH pass using this much CPU time raises SafetyTimeExceeded
    max_candidates: int = 10  # 5 (LKH default) left some tiny Noon–Bean instances suboptimal
    precision: int = 100  # LKH PRECISION; edge weights must stay below INT_MAX / (2·PRECISION)
    initial_period: int = 0  # 0 = LKH default (n/2); smaller speeds up the ascent on big instances
    compress_tiers: bool = True
    polish: bool = True  # exact node DP + move-opt on the float costs after LKH
    rebound: int = 1  # further passes with the best tour as the upper bound, while the scale gets ≥ 2× finer
    initial_tour: bool = False  # start every pass from its bound tour (INITIAL_TOUR_FILE; in a child process)


@dataclass
class LKHStats:
    atsp_nodes: int = 0
    contiguous: bool = True
    repaired: bool = False
    lkh_seconds: float = 0.0
    scaling: str = ""
    lkh_cost: float = 0.0  # float cost of the tour read back from LKH, before polishing
    passes: list = field(default_factory=list)  # per LKH pass: resolution [cost units] and tour cost
    extra: dict = field(default_factory=dict)


def cycle_successor(cf: Closed) -> np.ndarray:
    """succ (N,): the next node of each node on its set's zero cycle (v_1 → v_2 → … → v_1)."""
    succ = np.empty(len(cf.set_of_node), dtype=np.int64)
    for mem in cf.members:
        succ[mem] = np.roll(mem, -1)
    return succ


def noon_bean_matrix(cf: Closed, q: Quantized, ub_int: int) -> tuple[np.ndarray, np.ndarray]:
    """The ATSP integer matrix A (N, N) and the cycle successor of every node."""
    Q = q.Q
    N = Q.shape[0]
    succ = cycle_successor(cf)
    M = ub_int + 1
    rows = Q[succ]  # row v carries the costs of succ(v)
    A = rows + M
    A[rows >= q.forbidden] = q.forbidden
    same = cf.set_of_node[:, None] == cf.set_of_node[None, :]
    A[same] = q.forbidden
    A[np.arange(N), succ] = 0  # zero cycle inside each set (a 1-node set: its diagonal)
    np.fill_diagonal(A, 0)
    return A, succ


def _problem_text(A: np.ndarray) -> str:
    n = A.shape[0]
    body = "\n".join(" ".join(map(str, row)) for row in A.tolist())
    return (f"NAME : propcover_noon_bean\nTYPE : ATSP\nDIMENSION : {n}\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
            f"EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n{body}\nEOF\n")


def atsp_image(succ: np.ndarray, tour: np.ndarray) -> np.ndarray:
    """The Noon–Bean ATSP tour (N,) of a GTSP tour: each set entered at its tour node v, then
    v → succ(v) → … → pred(v) round the set's zero cycle (:func:`cycle_successor`), then the next set."""
    out = []
    for v in np.asarray(tour, dtype=np.int64).tolist():
        w = v
        while True:
            out.append(w)
            w = int(succ[w])
            if w == v:
                break
    return np.asarray(out, dtype=np.int64)


def _tour_file_text(img: np.ndarray) -> str:
    return (f"TYPE : TOUR\nDIMENSION : {len(img)}\nTOUR_SECTION\n" + "\n".join(str(int(i) + 1) for i in img)
            + "\n-1\nEOF\n")


_CHILD = """
import json, sys, time
import elkai._elkai as lkh
job = json.load(sys.stdin)
t = time.process_time()
tour = lkh.solve_problem(job["params"], job["problem"])
json.dump({"tour": [int(v) for v in tour], "cpu_s": time.process_time() - t}, sys.stdout)
"""


def solve_isolated(params: str, problem: str) -> tuple[list[int], float]:
    """(LKH tour (1-based ids), CPU seconds) from a fresh Python process running elkai once,
    so LKH state that elkai keeps between calls (INITIAL_TOUR_FILE) never reaches another call."""
    p = subprocess.run([sys.executable, "-c", _CHILD], input=json.dumps({"params": params, "problem": problem}),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"LKH child process exited with {p.returncode}: {p.stderr.strip()[-500:]}")
    out = json.loads(p.stdout)
    return out["tour"], float(out["cpu_s"])


def _params_text(o: LKHOptions, n_nodes: int, tour_file: str | None = None) -> str:
    lines = ["PROBLEM_FILE = :stdin:", f"RUNS = {o.runs}", f"SEED = {o.seed}",
             f"MAX_CANDIDATES = {o.max_candidates}", f"PRECISION = {o.precision}", "TRACE_LEVEL = 0"]
    lines.append(f"MAX_TRIALS = {o.max_trials or max(n_nodes, 100)}")
    limits = [t for t in (o.time_limit_s, o.safety_time_s) if t is not None]
    if limits:
        lines.append(f"TIME_LIMIT = {min(limits):.3f}")
    if o.initial_period:
        lines.append(f"INITIAL_PERIOD = {o.initial_period}")
    if tour_file is not None:
        lines.append(f"INITIAL_TOUR_FILE = {tour_file}")
    return "\n".join(lines) + "\n"


def read_back(cf: Closed, atsp_tour: np.ndarray) -> tuple[np.ndarray, bool]:
    """GTSP tour (first node visited in each set) from an ATSP tour; (nodes, cluster-contiguous)."""
    sets = cf.set_of_node[atsp_tour]
    change = np.flatnonzero(sets != np.roll(sets, 1))
    m = cf.n_sets
    contiguous = len(change) == m or (m == 1)
    if contiguous:
        return atsp_tour[change] if m > 1 else atsp_tour[:1], True
    _, first = np.unique(sets, return_index=True)  # repair: order of first visit, first node
    first.sort()
    return atsp_tour[first], False


def solve_noon_bean(cf: Closed, opts: LKHOptions, upper_bound: np.ndarray) -> tuple[np.ndarray, LKHStats]:
    """Best closed tour found by LKH on the Noon–Bean ATSP; ``upper_bound`` is a feasible tour of ``cf``."""
    if opts.precision < 1:
        raise ConfigError(f"gtsp/lkh_noon_bean.precision = {opts.precision} must be ≥ 1")
    if opts.rebound < 0:
        raise ConfigError(f"gtsp/lkh_noon_bean.rebound = {opts.rebound} must be ≥ 0")
    stats = LKHStats()
    budget = lkh_budget(opts.precision)
    C = np.where(cf.forbidden, np.inf, cf.W)
    bound = np.asarray(upper_bound, dtype=np.int64)
    q = quantize(C, cf.set_of_node, budget, compress_tiers=opts.compress_tiers, tour=bound)
    best, best_c = bound, cycle_cost(cf.W, bound)
    for k in range(opts.rebound + 1):
        seq = _lkh_pass(cf, opts, bound, q, budget, stats, first=k == 0)
        c = cycle_cost(cf.W, seq)
        stats.passes.append({"resolution": float(q.resolution), "cost": float(c)})
        if c < best_c:
            best, best_c = seq, c
        if k == opts.rebound or best is bound:
            break
        q_next = quantize(C, cf.set_of_node, budget, compress_tiers=opts.compress_tiers, tour=best)
        if q_next.scale < 2.0 * q.scale:  # no finer view of the costs: another pass would repeat this one
            break
        bound, q = best, q_next
    return best, stats


def _lkh_pass(cf: Closed, opts: LKHOptions, bound: np.ndarray, q: Quantized, budget: int, stats: LKHStats,
              first: bool) -> np.ndarray:
    """One LKH solve of the Noon–Bean ATSP quantised as ``q`` (bound tour ``bound``), read back,
    re-optimised over the nodes of each set and polished; never worse than ``bound``."""
    import elkai._elkai as lkh

    ub_edges = q.Q[bound, np.roll(bound, -1)]
    ub_int = int(ub_edges[ub_edges < q.forbidden].sum())  # a bound tour through forbidden edges: its finite part
    A, succ = noon_bean_matrix(cf, q, ub_int)
    if int(A.max()) > budget:  # never hand LKH a weight that aborts the process
        raise AssertionError(f"Noon–Bean weight {int(A.max())} exceeds the LKH budget {budget}")
    stats.atsp_nodes = int(A.shape[0])
    stats.scaling = q.describe() if first else f"{stats.scaling}; re-bound: {q.describe()}"
    if A.shape[0] < 3:
        seq = bound
    else:
        t0, c0 = time.perf_counter(), time.process_time()
        if opts.initial_tour:  # warm: from the bound tour, in a child process (module doc)
            with tempfile.TemporaryDirectory(prefix="propcover-lkh-") as tmp:
                tour_file = Path(tmp) / "initial.tour"
                tour_file.write_text(_tour_file_text(atsp_image(succ, bound)))
                ids, cpu_s = solve_isolated(_params_text(opts, A.shape[0], str(tour_file)), _problem_text(A))
            tour = np.asarray(ids, dtype=np.int64) - 1
        else:
            tour = np.asarray(lkh.solve_problem(_params_text(opts, A.shape[0]), _problem_text(A)), dtype=np.int64) - 1
            cpu_s = time.process_time() - c0
        stats.lkh_seconds += time.perf_counter() - t0
        if opts.safety_time_s is not None and cpu_s >= opts.safety_time_s:  # LKH's TIME_LIMIT may have cut it short
            raise SafetyTimeExceeded(
                f"LKH on the {A.shape[0]}-node Noon–Bean ATSP used {cpu_s:.1f} s of CPU, reaching its safety time "
                f"of {opts.safety_time_s:g} s before its budget (runs = {opts.runs}, max_trials = "
                f"{opts.max_trials or max(A.shape[0], 100)}) decided; a time-limited tour would depend on the "
                f"machine's load, so none is kept or cached. Raise gtsp.safety_time_s or lower the budget")
        if len(tour) != A.shape[0] or not np.array_equal(np.sort(tour), np.arange(A.shape[0])):
            # not a tour of the ATSP at all: fall back to the upper-bound tour
            stats.extra["lkh_invalid"] = f"LKH returned {len(tour)} ids for {A.shape[0]} nodes"
            contiguous, repaired = False, True
            seq = bound
        else:
            seq, contiguous = read_back(cf, tour)
            repaired = not contiguous
        stats.contiguous = stats.contiguous and contiguous
        stats.repaired = stats.repaired or repaired
    if first:
        stats.lkh_cost = cycle_cost(cf.W, seq)
    seq, c = best_nodes_for_order(cf.W, cf.set_of_node[seq], cf.members)
    if opts.polish:
        from propcover.plugins.gtsp.glns import improve

        seq = improve(cf, seq, seed=opts.seed)
    if cycle_cost(cf.W, seq) > cycle_cost(cf.W, bound):  # LKH did worse than the bound it was given
        seq = bound
    return seq
