# The TPDOs of leg 0's bus are lost for one cycle.
name: fault_frame_lost_one
description: The TPDOs of leg 0's bus are lost for one cycle.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_ticks: 1, kind: frame_loss, frames: tpdo, target: leg:0, expect: 'ride through'}
assertions:
  fault_detected: {max: 0}
  fault_safe: {max: 0}
  tracking_error_max_m: {max: 0.005}
  fault_peak_speed_mps: {max: 0.2}
