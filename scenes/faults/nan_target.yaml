# A NaN reaches the controller's target (its input).
name: fault_nan_target
description: A NaN reaches the controller's target (its input).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_ticks: 1, kind: nan, into: target, expect: 'controller stops (zero torque, disable)'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 2}
  fault_travel_100ms_m: {max: 0.03}
