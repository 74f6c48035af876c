# The drives' torque limit 0x6072 drops to 7 % of rated (0.74 N m of joint, above what holding the platform needs, below what the move asks) from the middle of the move on.
name: fault_torque_limit
description: The drives' torque limit 0x6072 drops to 7 % of rated (0.74 N m of joint, above what holding the platform needs, below what the move asks) from the middle of the move on.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: torque_limit, max_torque_per_mille: 70, target: all, expect: 'degraded: torque within the new limit'}
assertions:
  fault_detected: {max: 0}
  fault_peak_torque_after_Nm: {max: 0.742}
  tracking_error_max_m: {max: 0.02}
  final_position_error_m: {max: 0.02}
