# gtsp/windowed: A large GTSP in windows of consecutive clusters, entries and exits fixed by a coarse tour (#23).
# Windows along a coarse tour (plugins/gtsp/windowed.py): their size, the seam pass, the inner backend.
# generated from propcover.plugins.gtsp.stages.WindowedParams by `make configs`: edit the dataclass, not this file
plugin: windowed
window_sets: 100  # most sets per window: a piece of the coarse tour solved as one GTSP; an instance of no more sets, or without set_group, is solved whole by inner
seam_sets: 10  # sets on each side of a window boundary solved again between their fixed neighbours, kept when cheaper (0 = no seam pass)
inner: ${window_gtsp}  # the backend of the coarse tour, the windows and the seams (config: ${window_gtsp}: window_gtsp=glns for GLNS)
