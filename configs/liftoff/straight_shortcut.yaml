plugin: straight_shortcut
max_states_checked: 200000   # RRT-Connect budget when the straight line fails (configurations checked)
safety_time_s: 120.0         # wall-clock safety net per query [s]: fails the node
seed: 0
range: 0.0
shortcut_attempts: 200
