name: default
description: Task mode, quintic moves to a 90 deg tilt, a 75 deg torsion, a horizontal translation beyond the footprint and a large vertical translation, each held, then home.
phases:
  - name: tour
    mode: task
    duration_s: 15.0
    trajectory:
      - move: {tilt: {azimuth_deg: 