# window_gtsp/glns: GLNS as the solver of gtsp/windowed's coarse tour, windows and seams, with
# gtsp/glns's params.
defaults:
  - /gtsp/glns@_here_
  - _self_
