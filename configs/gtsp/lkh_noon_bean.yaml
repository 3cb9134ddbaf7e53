# Noon–Bean GTSP→ATSP transformation solved by LKH-3 through elkai (see plugins/gtsp/noon_bean.py)
plugin: lkh_noon_bean
runs: 1
max_trials: 0          # 0 = max(number of ATSP nodes (LKH default), 100)
seed: 1
time_limit_s: null     # LKH TIME_LIMIT per run [CPU s]; null = none (keeps the result deterministic)
max_candidates: 10
precision: 100
initial_period: 0      # 0 = LKH default
compress_tiers: true
polish: true
