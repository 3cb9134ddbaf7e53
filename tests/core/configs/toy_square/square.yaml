plugin: square
work_s: 0.0
round_to: 6
