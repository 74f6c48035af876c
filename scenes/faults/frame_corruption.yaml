# 0.5 % of the PDOs on every bus get one bit flipped (undetected) for 0.5 s.
name: fault_frame_corruption
description: 0.5 % of the PDOs on every bus get one bit flipped (undetected) for 0.5 s.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_s: 0.5, kind: frame_corruption, rate: 0.005, frames: pdo, target: all, expect: 'no unsafe motion'}
assertions:
  fault_travel_100ms_m: {max: 0.03}
  fault_peak_speed_mps: {max: 1.5}
