# One encoder jumps by 3000 counts (8.4 mrad of joint, below the implausible-step bound of
# ControllerSide, 2 x overspeed over a period) and stays off: the consistency monitor names it.
name: fault_encoder_jump_small
description: One encoder jumps by 3000 counts (below the step bound); the monitor names it, degraded hold.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_jump, counts: 3000, target: joint:6, expect: 'monitor names joint 6: dropped from the kinematics, pose held'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 3}
  fault_safe_cycles: {min: 0, max: 3}
  fault_degraded: {min: 1}
  fault_encoder_named_joint: {min: 6, max: 6}
  fault_dropped_sensors: {min: 1, max: 1}
  fault_master_safe_stop: {max: 0}
  fault_travel_m: {max: 0.01}
  fault_peak_speed_mps: {max: 0.2}
