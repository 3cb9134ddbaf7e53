plugin: random
n: 200000
seed: 0
work_s: 0.0
