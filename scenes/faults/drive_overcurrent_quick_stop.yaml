# A drive faults with overcurrent (0x2F00 = 0x2300) in the middle of a move; policy quick_stop (the reaction before the degraded mode).
name: fault_drive_overcurrent_quick_stop
description: A drive faults with overcurrent (0x2F00 = 0x2300) in the middle of a move; policy quick_stop (the reaction before the degraded mode).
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
  - {at_s: 0.3, kind: drive_fault, cause: overcurrent, target: joint:4, expect: 'master quick-stops all drives (on_drive_fault: quick_stop)'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 3}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
  fault_drives_faulted: {min: 1, max: 1}
