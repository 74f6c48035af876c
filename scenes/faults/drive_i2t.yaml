# A drive reports an I2t overload (0x2F00 = 0x2310) in the middle of a move.
name: fault_drive_i2t
description: A drive reports an I2t overload (0x2F00 = 0x2310) in the middle of a move.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: drive_fault, cause: i2t, target: joint:8, expect: 'degraded: drive isolated, the other 8 hold the pose'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 1}
  fault_safe_cycles: {min: 0, max: 3}
  fault_degraded: {min: 1}
  fault_master_safe_stop: {max: 0}
  fault_dropped_actuators: {min: 1, max: 1}
  fault_dropped_sensors: {max: 0}
  fault_travel_m: {max: 0.008}
  fault_peak_speed_mps: {max: 0.2}
  fault_peak_torque_ratio: {max: 1}
  fault_drives_faulted: {min: 1, max: 1}
