"""Lift-off refinement for the assembly stage: planner restarts + partial shortcuts, over ``ctx.map``.

One map item per lift-off path (a pure function of its arguments, as in ``connector.parallel``),
so the result does not depend on the number of workers.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from propcover.plugins.connector.parallel import plan_chunk, chunks, tools


def _refine_chunk(item: tuple) -> list[tuple[np.ndarray, dict]]:
    """Restart the planner and shorten every candidate of a chunk of lift-offs -> [(path, stats)]."""
    robot, model, planner_name, planner_params, shorten_params, jobs = item
    from propcover.core.params import build_params
    from propcover.plugins.liftoff.shorten import ShortenParams, resample, segment_costs, shorten, tool_travel

    con = tools(robot, model)
    sp = build_params(ShortenParams, shorten_params, "assembly.shorten")
    out = []
    for Q0, seeds in jobs:
        Q0 = np.asarray(Q0, float)
        plans = plan_chunk((robot, model, planner_name, planner_params, [(Q0[0], Q0[-1], s) for s in seeds]))
        cands = [Q0] + [Q for ok, Q, _, _ in plans if ok and len(Q) >= 2]
        best, best_cost, accepted = Q0, np.inf, 0
        for k, Q in enumerate(cands):
            S, st = shorten(Q, con.checker, sp, seed=int(seeds[0] if len(seeds) else 0) + k)
            c = float(segment_costs(con.kin, resample(S, sp.step), sp).sum())
            if c < best_cost:
                best, best_cost, accepted = S, c, st["accepted"]
        out.append((best, {"candidates": len(cands), "accepted": accepted,
                           "tool_travel_before_m": tool_travel(con.kin, Q0),
                           "tool_travel_after_m": tool_travel(con.kin, best)}))
    return out


def refine_liftoffs(ctx: Any, robot: Any, model: Any, planner_name: str, planner_params: dict,
                    shorten_params: dict, paths: list[np.ndarray], seeds: list[list[int]],
                    desc: str = "shorten lift-offs") -> list[tuple[np.ndarray, dict]]:
    """For each lift-off path: plan again from its ends with each of its ``seeds``, shorten the
    given path and every new one (``liftoff.shorten``), keep the cheapest. Returns (path, stats)."""
    jobs = [(np.asarray(Q, float), [int(s) for s in ss]) for Q, ss in zip(paths, seeds)]
    items = [(robot, model, planner_name, dict(planner_params), dict(shorten_params), jobs[a:b])
             for a, b in chunks(len(jobs), 1)]
    res = ctx.map(_refine_chunk, items, desc=desc)
    return [r for chunk in res for r in chunk]
