plugin: fcl
motion_step_m: 0.02      # max robot-sphere travel between checked states of a motion [m]
motion_min_step_m: 0.0025
planning_margin_m: 0.002  # δ: planned states keep d_O > δ and clearance ≥ d_safe + δ [m]
