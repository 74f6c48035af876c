# One sample of one encoder off by 200000 counts (0.57 rad of joint).
name: fault_encoder_spike
description: One sample of one encoder off by 200000 counts (0.57 rad of joint).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_spike, counts: 200000, target: joint:3, expect: 'controller stops: implausible step'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 2}
  fault_travel_100ms_m: {max: 0.03}
