# The controller misses 20 deadlines in a row (10 ms).
name: fault_overrun_long
description: The controller misses 20 deadlines in a row (10 ms).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: overrun, ticks: 20, expect: 'ride through (the master repeats the last RPDOs)'}
assertions:
  fault_detected: {max: 0}
  fault_safe: {max: 0}
  tracking_error_max_m: {max: 0.006}
  fault_peak_speed_mps: {max: 0.2}
