# One encoder jumps by 50000 counts (0.14 rad of joint) and stays off.
name: fault_encoder_jump
description: One encoder jumps by 50000 counts (0.14 rad of joint) and stays off.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_jump, counts: 50000, target: joint:6, expect: 'controller stops: implausible step'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 2}
  fault_travel_100ms_m: {max: 0.03}
