# collab_drift.yaml on the AS-BUILT plant with the controller on the FITTED model (pipeline output)
# (target <= 1 mm over 10 s). Friction compensation OFF: in collaborative mode it takes away the
# joint friction that holds the robot against the fitted model's residual gravity error (measured:
# 1.4 mm with it, 0.94 mm without).
name: asbuilt_collab_drift_fitted
description: Collaborative mode without interaction for 10 s on the as-built plant, fitted model.
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
controller:
  robot_file: ../robot/fitted/rapr9_asbuilt_fitted.yaml
  friction_compensation: false
phases:
  - name: still
    mode: collaborative
    duration_s: 10.0
assertions:
  drift_max_m: {max: 0.001}
  fault_ticks: {max: 0}
