# Joint 4's encoder freezes in the middle of a move that turns it (42 mrad to the end): the
# consistency monitor (9 encoders for 6 DoF, plugin/tick ControllerSide) names joint 4, drops it
# from the kinematics (the other 8 give the pose) and holds the pose. Unmonitored, the controller
# chases its wrong pose: 125 mm of travel at 1.4 m/s (README Faults).
name: fault_encoder_freeze
description: An encoder freezes on a joint the move turns; the monitor names it, degraded hold.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_freeze, target: joint:4, expect: 'monitor names joint 4: dropped from the kinematics, pose held'}
assertions:
  fault_detected: {min: 1}
  fault_detect_cycles: {min: 0, max: 40}
  fault_safe_cycles: {min: 0, max: 40}
  fault_degraded: {min: 1}
  fault_encoder_named_joint: {min: 4, max: 4}
  fault_dropped_sensors: {min: 1, max: 1}
  fault_dropped_actuators: {max: 0}
  fault_master_safe_stop: {max: 0}
  fault_travel_m: {max: 0.01}
  fault_peak_speed_mps: {max: 0.2}
  fk_error_max_m: {max: 0.001}
