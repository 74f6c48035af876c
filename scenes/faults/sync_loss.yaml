# Every SYNC is lost from the middle of a move on.
name: fault_sync_loss
description: Every SYNC is lost from the middle of a move on.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: sync_loss, target: all, expect: 'master: TPDO missing -> quick stop; drives fault 0x8100'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 3}
  fault_safe_cycles: {min: 0, max: 4}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
