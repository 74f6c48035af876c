# A NaN reaches one drive's encoder sample.
name: fault_nan_encoder
description: A NaN reaches one drive's encoder sample.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, duration_ticks: 1, kind: nan, into: encoder, target: joint:7, expect: 'controller stops (NaN reads as count 0, an implausible step); the drive faults (0x8400) -> master quick-stops all'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 2}
  fault_travel_100ms_m: {max: 0.03}
  fault_drives_faulted: {min: 1}
  fault_master_safe_stop: {min: 1}
