# 1 % of the frames on every bus are lost for 0.5 s.
name: fault_frame_loss_rate
description: 1 % of the frames on every bus are lost for 0.5 s.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_s: 0.5, kind: frame_loss, rate: 0.01, target: all, expect: 'ride through'}
assertions:
  fault_detected: {max: 0}
  fault_safe: {max: 0}
  tracking_error_max_m: {max: 0.005}
  fault_peak_speed_mps: {max: 0.2}
