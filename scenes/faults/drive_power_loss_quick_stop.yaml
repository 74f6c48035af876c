# One drive loses its supply in the middle of a move (no frames, no torque); policy quick_stop (the reaction before the degraded mode).
name: fault_drive_power_loss_quick_stop
description: One drive loses its supply in the middle of a move (no frames, no torque); policy quick_stop (the reaction before the degraded mode).
drives: canopen
controller: {on_drive_fault: quick_stop}
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: drive_power_loss, target: joint:2, expect: 'master: TPDO missing -> quick stop all (on_drive_fault: quick_stop)'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 4}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
