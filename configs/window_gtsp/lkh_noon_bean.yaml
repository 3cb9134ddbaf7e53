# window_gtsp/lkh_noon_bean: the solver of the coarse tour, each window and each seam of
# gtsp/windowed (tour_gtsp=windowed): gtsp/lkh_noon_bean's params.
defaults:
  - /gtsp/lkh_noon_bean@_here_
  - _self_
