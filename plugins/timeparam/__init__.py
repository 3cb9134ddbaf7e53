"""Timeparam family: time-optimal trajectories along the C-space path (paper III-E, eq. 8)."""
