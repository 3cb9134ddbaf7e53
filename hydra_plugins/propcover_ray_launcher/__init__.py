"""propcover's Hydra launcher on Ray: ``propcover run -m hydra/launcher=propcover_ray ...``.

A package in Hydra's ``hydra_plugins`` namespace, so Hydra finds it by scanning; see
docs/distributed.md. It does not import Ray until a sweep is launched with it.
"""
