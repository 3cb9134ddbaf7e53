"""Exporters: user-facing files (MCAP, CSV, limits, plots) and rerun playback of trajectories."""
