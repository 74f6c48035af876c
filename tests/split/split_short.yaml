# A short split-HIL test scenario (tests/split): 0.5 s of canopen_accel_2g's x motion through the
# CANopen master and nine emulated drives.
name: split_short
description: 0.5 s task-mode sinusoid along x over nine emulated CANopen drives (split-process tests).
drives: canopen
phases:
  - name: x
    mode: task
    duration_s: 0.5
    trajectory:
      - sinusoid: {axis: x, amplitude: 0.05, frequency_hz: 5.5, cycles: 2}
      - hold: 0.136
assertions:
  fault_ticks: {max: 0}
