# tour_gtsp/glns: GLNS as the solver of the `tour` node (and of ll_graph's lazy rounds), with
# gtsp/glns's params; `gtsp=glns` sets the guide's solver.
defaults:
  - /gtsp/glns@_here_
  - _self_
