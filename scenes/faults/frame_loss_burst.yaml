# Every frame on leg 1's bus is lost for 5 cycles (2.5 ms).
name: fault_frame_loss_burst
description: Every frame on leg 1's bus is lost for 5 cycles (2.5 ms).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_ticks: 5, kind: frame_loss, target: leg:1, expect: 'master: TPDO missing -> quick stop all'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 3}
  fault_safe_cycles: {min: 0, max: 4}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
