"""Verify family: independent verification of the trajectory and the paper's Table I metrics."""
