# An operator knocks the handle with 30 N for 20 ms.
name: fault_operator_impulse
description: An operator knocks the handle with 30 N for 20 ms.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: impulse, force_N: [30, 0, 0], expect: 'ride through (compliance)'}
assertions:
  fault_detected: {max: 0}
  fault_travel_m: {max: 0.04}
  final_position_error_m: {max: 0.002}
