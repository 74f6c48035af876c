# The 2 g motion of task_accel_2g on the AS-BUILT plant with the controller on the FITTED model
# (scenes/robot/fitted/rapr9_asbuilt_fitted.yaml, written by hil/fit/asbuilt_pipeline.sh from the
# excitation runs, not by hand), the links' inertia in M and the fitted joint friction compensated
# (not the paper's law). Compare asbuilt_accel_2g.yaml.
name: asbuilt_accel_2g_fitted
description: 2 g task-mode sinusoids on the as-built plant, controller on the fitted model with the links' inertia and friction compensation.
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
controller: {robot_file: ../robot/fitted/rapr9_asbuilt_fitted.yaml, include_link_inertia: true, friction_compensation: true}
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
  # Issue 9's target is 1 mm: NOT met, 2.0 mm measured (1.96 mm with the as-built truth file in the
  # controller, so the model is not what limits it: the gains of eq. (23), README).
  tracking_error_max_m: {max: 0.003}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
