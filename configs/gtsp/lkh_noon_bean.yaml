# gtsp/lkh_noon_bean: Noon–Bean GTSP→ATSP transformation solved by LKH-3 (elkai)
# LKH-3 on the Noon–Bean ATSP of the GTSP: restarts, trial budget, seed, integer scaling.
# generated from propcover.plugins.gtsp.stages.LKHNoonBeanParams by `make configs`: edit the dataclass, not this file
plugin: lkh_noon_bean
runs: 3  # LKH RUNS (independent restarts; one run misses tours with fewer lift-offs)
max_trials: 0  # LKH MAX_TRIALS per run; 0 = max(number of ATSP nodes (LKH default), 100)
seed: 1  # LKH SEED (also seeds the upper-bound tour)
safety_time_s: null  # safety net [s of CPU per LKH pass]: reaching it fails the node; runs × max_trials decide the tour; null = none
max_candidates: 10  # LKH MAX_CANDIDATES (5 left tiny Noon–Bean instances suboptimal)
precision: 100  # LKH PRECISION; weights must stay below INT_MAX/(2·PRECISION)
initial_period: 0  # LKH INITIAL_PERIOD of the ascent; 0 = LKH default
compress_tiers: true  # shrink the gaps between cost tiers before integer scaling
polish: true  # exact node DP + move-opt on the float costs after LKH
rebound: 1  # further LKH passes with the best tour so far as the upper bound, each while it makes the integer scale ≥ 2× finer (0 = one pass)
initial_tour: false  # start every LKH pass from its upper-bound tour (INITIAL_TOUR_FILE, run in a child process); set by tour_gtsp=lkh_warm (#22)
