# simulate/none: No simulation: an empty Simulation (``simulated = False``), so nothing is written for it.
# Params of a stage that takes none.
# generated from propcover.core.params.NoParams by `make configs`: edit the dataclass, not this file
plugin: none
