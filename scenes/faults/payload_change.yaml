# 0.5 kg lands on the platform during the move.
name: fault_payload_change
description: 0.5 kg lands on the platform during the move.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: payload, mass_kg: 0.5, expect: 'ride through (sag)'}
assertions:
  fault_detected: {max: 0}
  tracking_error_max_m: {max: 0.015}
  fault_peak_speed_mps: {max: 0.2}
