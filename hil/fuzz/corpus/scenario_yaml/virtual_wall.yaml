name: virtual_wall
description: Hand pushes 0.15 m radially against a 0.1 m virtual cylinder.
controller:
  collaborative_damping: [2.0, 0.05]
  wall: {centre_xy_m: [0, 0], radius_m: 0.1}
phases:
  - name: push
    mode: virtual_wall
    duration_s: 6.0
    operator:
      type: hand
      stiffness_N_per_m: 200
      damping_Ns_per_m: 20
      path:
        - {offset_m: [0.15, 0, 0], duration_s: 2.0}
        - {offset_m: [0.15, 0, 0], duration_s: 1.0}
        - {offset_m: [0, 0.15, 0], duration_s: 2.0}
        - {offset_m: [0, 0.15, 0], duration_s: 1.0}
assertions:
  wall_penetration_max_m: {max: 0.04}
  wall_force_max_N: {min: 3}
  passivity_excess_J: {max: 0.01}
  fault_ticks: {max: 0}
