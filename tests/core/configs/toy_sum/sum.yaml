plugin: sum
work_s: 0.0
