plugin: fcl
motion_step_m: 0.02      # max robot-sphere travel between checked states of a motion [m]
motion_min_step_m: 0.0025
