# collab_drift.yaml on the AS-BUILT plant with the paper's law on the NOMINAL model: the model does not
# know the 0.3 kg tool (2.9 N of weight uncompensated) nor the heavier links, so the robot sinks until
# the joint friction or the joint limits hold it (the assertion is that it moves). Compare
# asbuilt_collab_drift_fitted.yaml.
name: asbuilt_collab_drift
description: Collaborative mode without interaction for 10 s on the as-built plant, nominal model.
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
phases:
  - name: still
    mode: collaborative
    duration_s: 10.0
assertions:
  drift_max_m: {min: 0.001}
  fault_ticks: {max: 0}
