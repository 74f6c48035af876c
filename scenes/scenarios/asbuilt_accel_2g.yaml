# The 2 g motion of task_accel_2g on the AS-BUILT plant (scenes/robot/asbuilt/rapr9_asbuilt.yaml: tool
# payload, link masses, joint-side inertia, per-joint friction, encoder offsets) with the paper's law on
# the NOMINAL model. Compare asbuilt_accel_2g_fitted.yaml (the same on the fitted model).
name: asbuilt_accel_2g
description: 2 g task-mode sinusoids on the as-built plant, paper's law on the nominal model.
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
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
  peak_linear_accel_mps2: {min: 15.0}   # the as-built robot is heavier (payload, links): 19.2 m/s^2 measured with the paper law
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
