"""GTSP family: instance/tour types, backends (``lkh_noon_bean``, ``glns``), GTSP-LIB files, CLI.

    from propcover.plugins.gtsp import solve, GTSPInstance
    tour = solve(instance, backend="glns", seed=0)

``solve`` is the one interface the connector stages call; ``solve_with_stats`` also gives
wall time and solver statistics. ``read_gtsp`` / ``write_gtsp`` handle ``.gtsp`` files.
"""
from propcover.plugins.gtsp.api import BACKENDS, SolveResult, solve, solve_with_stats
from propcover.plugins.gtsp.artifacts import GTSPInstance, GTSPTour, check_tour, tour_cost
from propcover.plugins.gtsp.gtsplib import parse_gtsp, read_gtsp, write_gtsp

__all__ = ["BACKENDS", "GTSPInstance", "GTSPTour", "SolveResult", "check_tour", "parse_gtsp", "read_gtsp",
           "solve", "solve_with_stats", "tour_cost", "write_gtsp"]
