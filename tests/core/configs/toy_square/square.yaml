plugin: square
work_s: 0.0
round_to: 6
chunk_work_s: 0.0
mark_dir: ''
