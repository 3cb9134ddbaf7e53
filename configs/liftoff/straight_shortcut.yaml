plugin: straight_shortcut
time_limit_s: 2.0
seed: 0
range: 0.0
shortcut_attempts: 200
