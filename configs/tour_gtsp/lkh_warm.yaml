# tour_gtsp/lkh_warm: the LL tour's fast budget (#22): LKH warm-started from the upper-bound tour
# on 3 runs of 100 trials instead of 3 of N (N = ATSP nodes). Test 2 at 17°: 33 s of LKH instead
# of 161 s, cost +0.54 of 1.43e6; whole runs at −30° / −23.3° / −16.7° / 17°: tool path −9.8 /
# +3.1 / +0.7 / +0.7 %, trajectory −4.7 / +0.8 / +2.3 / +1.0 %, same points and lift-offs,
# verified. Not the default until a 10-angle sweep keeps every angle within 2 % (docs/stages/gtsp.md).
defaults:
  - lkh_noon_bean
  - _self_
runs: 3
max_trials: 100
initial_tour: true
