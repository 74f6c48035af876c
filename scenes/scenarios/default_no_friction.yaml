# What-if: the default tour with the plant's joint friction switched off, to show that the friction is
# what stalls the weak rotational stiffness of eq. (23) short of the commanded tilt and torsion.
name: default_no_friction
description: The default tour on a frictionless plant (what-if; the robot file has joint friction). Task mode, quintic moves to a 90 deg tilt, a 75 deg torsion, a horizontal translation beyond the footprint and a large vertical translation, each held, then home.
plant:
  joint_friction_scale: 0.0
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
  max_tilt_reached_deg: {min: 89.0}
  max_torsion_reached_deg: {min: 74.0}
  max_horizontal_offset_m: {min: 0.25}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
