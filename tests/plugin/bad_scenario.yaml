name: bad
phases:
  - mode: task
    duration_s: 1
    trajectory:
      - move: {offset_m: [0.9, 0, 0], duration_s: 1}
