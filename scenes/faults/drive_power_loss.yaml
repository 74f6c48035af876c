# One drive loses its supply in the middle of a move (no frames, no torque).
name: fault_drive_power_loss
description: One drive loses its supply in the middle of a move (no frames, no torque).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: drive_power_loss, target: joint:2, expect: 'master: TPDO missing -> quick stop all'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 4}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
