name: default
description: Task mode, quintic moves to a 90 deg tilt, a 75 deg torsion, a horizontal translation beyond the footprint and a large vertical translation, each held, then home.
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
  max_tilt_reached_deg: {min: 80.0}      # 90 commanded; the paper's K_r = 3 N m stalls against joint friction (README)
  max_torsion_reached_deg: {min: 60.0}   # 75 commanded; same reason
  max_horizontal_offset_m: {min: 0.25}
  fault_ticks: {max: 0}
  closure_violation_max_m: {max: 1.0e-4}
