# Leg 2's bus goes bus-off in the middle of a move.
name: fault_bus_off_leg
description: Leg 2's bus goes bus-off in the middle of a move.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: bus_off, target: leg:2, expect: 'master quick-stops legs 0, 1; leg 2 faults on SYNC loss'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 3}
  fault_safe_cycles: {min: 0, max: 4}
  fault_travel_100ms_m: {max: 0.03}
  fault_master_safe_stop: {min: 1}
  fault_drives_faulted: {min: 3}
