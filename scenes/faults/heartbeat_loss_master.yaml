# The master's heartbeat is lost (drives' consumer time 50 ms).
name: fault_heartbeat_loss_master
description: The master's heartbeat is lost (drives' consumer time 50 ms).
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: heartbeat_loss, target: master, expect: 'drives fault 0x8130 -> master quick-stops all'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 103}
  fault_safe_cycles: {min: 0, max: 104}
  fault_travel_100ms_m: {max: 0.03}
  fault_drives_faulted: {min: 1}
