# Noon–Bean GTSP→ATSP transformation solved by LKH-3 through elkai (see plugins/gtsp/noon_bean.py)
plugin: lkh_noon_bean
runs: 3                # LKH restarts: with 1 run the LL tours of the default scene at -30° and of Test 2 took a lift-off more than 3 runs find
max_trials: 0          # 0 = max(number of ATSP nodes (LKH default), 100)
seed: 1
safety_time_s: null    # CPU-time safety net per LKH pass [s]: fails the node (runs × max_trials decide); null = none
max_candidates: 10
precision: 100
initial_period: 0      # 0 = LKH default
compress_tiers: true
polish: true
rebound: 1             # another pass with the best tour as the bound when that scales the costs ≥ 2× finer
