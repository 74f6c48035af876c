# task_accel_2g with the links' inertia in M: its tracking error against the paper's law shows what eq. (16) costs.
# Task mode: smooth-start sinusoids whose target acceleration peaks above 2 g along +-x, +-y and +-z
# (offset = A (1 - cos(2 pi f t)) / 2, peak target acceleration A/2 (2 pi f)^2 = 0.05/2 (2 pi 5.5)^2 = 29.9 m/s^2; the
# measured platform acceleration is lower: the paper's law lags, see README).
name: task_accel_2g_link_inertia
description: With the links' inertia added to M (an option; the paper leaves it out), task-mode sinusoids reaching >= 2 g in +-x, +-y, +-z (target and measured platform acceleration).
controller:
  include_link_inertia: true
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
