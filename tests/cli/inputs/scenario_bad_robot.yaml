name: bad_robot
robot: robot_nan.yaml
phases:
  - name: still
    mode: collaborative
    duration_s: 0.01
