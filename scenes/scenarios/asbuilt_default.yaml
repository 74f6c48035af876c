# The Fig. 5 tour of default.yaml on the AS-BUILT plant (scenes/robot/asbuilt/rapr9_asbuilt.yaml) with
# the paper's law on the NOMINAL model. Compare asbuilt_default_fitted.yaml.
name: asbuilt_default
description: Task-mode tour of the Fig. 5 poses on the as-built plant, paper's law on the nominal model.
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
phases:
  - name: tour
    mode: task
    duration_s: 15.0
    trajectory:
      - move: {tilt: {azimuth_deg: 0, angle_deg: 90}, duration_s: 1.5}
      - hold: 1.0
      - move: {duration_s: 1.5}
      - move: {torsion_deg: 75, duration_s: 1.5}
      - hold: 1.0
      - move: {duration_s: 1.5}
      - move: {offset_m: [0.26, 0, 0], duration_s: 1.5}
      - hold: 1.0
      - move: {offset_m: [0, 0, -0.15], duration_s: 1.5}
      - hold: 1.0
      - move: {duration_s: 1.5}
      - hold: 0.5
assertions:
  max_tilt_reached_deg: {min: 75.0}
  max_torsion_reached_deg: {min: 55.0}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
