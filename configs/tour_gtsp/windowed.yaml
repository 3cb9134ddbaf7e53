# tour_gtsp/windowed: the LL tour in windows along a coarse tour (#23 point 2, plugins/gtsp/windowed.py):
# cluster representatives and lift-off ends first, then windows of <= window_sets consecutive sets
# with fixed entries and exits, solved in parallel, then the seams. Each solve is `inner`
# (${window_gtsp}: lkh_noon_bean by default). Test 2: docs/stages/gtsp.md.
defaults:
  - /gtsp/windowed@_here_
  - _self_
