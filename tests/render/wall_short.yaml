# A short virtual-wall push for the image tests (label `image`): the hand pushes the platform 0.15 m
# out along x against the 0.1 m cylinder in 1 s and holds 0.5 s (0.75 s of simulation per 1000 ticks).
name: wall_short
description: Short push against the 0.1 m virtual cylinder (image tests).
controller:
  collaborative_damping: [2.0, 0.05]
  wall: {centre_xy_m: [0, 0], radius_m: 0.1}
phases:
  - name: push
    mode: virtual_wall
    duration_s: 1.5
    operator:
      type: hand
      stiffness_N_per_m: 200
      damping_Ns_per_m: 20
      path:
        - {offset_m: [0.15, 0, 0], duration_s: 1.0}
        - {offset_m: [0.15, 0, 0], duration_s: 0.5}
assertions:
  wall_force_max_N: {min: 1}
  fault_ticks: {max: 0}
