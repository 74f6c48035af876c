# The controller misses one deadline (one tick skipped).
name: fault_overrun_one
description: The controller misses one deadline (one tick skipped).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: overrun, ticks: 1, expect: 'ride through'}
assertions:
  fault_detected: {max: 0}
  fault_safe: {max: 0}
  tracking_error_max_m: {max: 0.005}
  fault_peak_speed_mps: {max: 0.2}
