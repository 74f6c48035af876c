# One joint's encoder reading freezes in the middle of a move.
name: fault_encoder_freeze
description: One joint's encoder reading freezes in the middle of a move.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_freeze, target: joint:1, expect: 'not detected (no consistency monitor): rides through'}
assertions:
  fault_detected: {max: 0}
  tracking_error_max_m: {max: 0.005}
  fk_error_max_m: {max: 0.001}
