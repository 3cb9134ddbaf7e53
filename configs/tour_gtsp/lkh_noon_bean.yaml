# tour_gtsp/lkh_noon_bean: the solver of the `tour` node (the LL-GTSP) and of ll_graph's lazy
# rounds: gtsp/lkh_noon_bean's params (cold, 3 runs × N trials), so the tour is the one it was.
# `tour_gtsp=lkh_warm` is the fast budget (warm start, 3 × 100 trials; docs/stages/gtsp.md, #22);
# `tour_gtsp=glns` picks GLNS for the tour; `gtsp=...` sets the guide's solver.
defaults:
  - /gtsp/lkh_noon_bean@_here_
  - _self_
