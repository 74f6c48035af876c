# The 2 g motion of task_accel_2g, through the CANopen master and nine emulated drives.
# Task mode: smooth-start sinusoids whose target acceleration peaks above 2 g along +-x, +-y and +-z
# (offset = A (1 - cos(2 pi f t)) / 2, peak target acceleration A/2 (2 pi f)^2 = 0.05/2 (2 pi 5.5)^2 = 29.9 m/s^2; the
# measured platform acceleration is lower: the paper's law lags, see README).
name: canopen_accel_2g
description: Over nine emulated CANopen SGD7S drives and the master (CST, SYNC every 500 us), task-mode sinusoids reaching >= 2 g in +-x, +-y, +-z (target and measured platform acceleration).
drives: canopen
phases:
  - name: x
    mode: task
    duration_s: 1.3
    trajectory:
      - sinusoid: {axis: x, amplitude: 0.05, frequency_hz: 5.5, cycles: 5}
      - hold: 0.3
  - name: y
    mode: task
    duration_s: 1.3
    trajectory:
      - sinusoid: {axis: y, amplitude: 0.05, frequency_hz: 5.5, cycles: 5}
      - hold: 0.3
  - name: z
    mode: task
    duration_s: 1.3
    trajectory:
      - sinusoid: {axis: z, amplitude: 0.05, frequency_hz: 5.5, cycles: 5}
      - hold: 0.3
assertions:
  peak_linear_accel_mps2: {min: 19.62}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
