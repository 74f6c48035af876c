# Task mode: rotational sinusoids about x and z with a target angular acceleration above 200 rad/s^2
# (A = 16 deg = 0.279 rad, f = 7.5 Hz: target A/2 (2 pi f)^2 = 310 rad/s^2; the measured one is lower).
name: task_accel_200rad
description: Task-mode rotational sinusoids reaching >= 200 rad/s^2.
phases:
  - name: rx
    mode: task
    duration_s: 1.0
    trajectory:
      - sinusoid: {axis: rx, amplitude: 16, frequency_hz: 7.5, cycles: 5}
      - hold: 0.3
  - name: rz
    mode: task
    duration_s: 1.0
    trajectory:
      - sinusoid: {axis: rz, amplitude: 16, frequency_hz: 7.5, cycles: 5}
      - hold: 0.3
assertions:
  peak_angular_accel_rad_per_s2: {min: 200}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
