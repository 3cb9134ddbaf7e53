# tour_gtsp/lkh_noon_bean: the solver of the `tour` node (the LL-GTSP, ~400 sets on Test 2) and
# of ll_graph's lazy rounds. gtsp/lkh_noon_bean's params, with a warm start from the upper-bound
# tour and 3 runs of 100 trials instead of 3 of N (N = ATSP nodes): on Test 2 at 17° 33 s of
# LKH instead of 161 s for a cost 0.5 units (of 1.43e6) above; docs/stages/gtsp.md (#22).
# `tour_gtsp=glns` picks GLNS for the tour; `gtsp=...` sets the guide's solver.
defaults:
  - /gtsp/lkh_noon_bean@_here_
  - _self_
runs: 3
max_trials: 100
initial_tour: true
