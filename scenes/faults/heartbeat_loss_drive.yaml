# One drive's heartbeat is lost (master's consumer time 30 ms).
name: fault_heartbeat_loss_drive
description: One drive's heartbeat is lost (master's consumer time 30 ms).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: heartbeat_loss, target: joint:5, expect: 'master quick-stops all'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 61}
  fault_safe_cycles: {min: 0, max: 63}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
