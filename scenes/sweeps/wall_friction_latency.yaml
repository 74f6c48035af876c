# The virtual wall vs friction and latency: the hand pushes 5 cm beyond a 0.1 m virtual cylinder
# (virtual_wall) while the joints' Coulomb and viscous friction, the drives' command latency (0-40 cycles = 0-20 ms), their
# torque-constant error and the encoders' noise are sampled (plant.* bench keys, ideal drives).
# Metrics: penetration (assertion <= 40 mm), wall force, passivity excess (stability).
name: wall_friction_latency
description: Virtual wall of Fig. 10 with the joint friction, the drive latency (0-20 ms), torque-constant error and encoder noise sampled.
scenario: ../scenarios/virtual_wall.yaml
samples: 120
seed: 2026
sampling: lhs
plant:
  - {name: coulomb, path: "legs[*].actuated_joints[*].friction.coulomb_Nm", nominal: 0.08, dist: lognormal, sigma: 0.5}
  - {name: viscous, path: "legs[*].actuated_joints[*].friction.viscous_Nms_per_rad", nominal: 0.02, dist: lognormal, sigma: 0.5}
bench:
  - {name: latency_cycles, path: plant.drive_latency_cycles, nominal: 1, dist: uniform, low: -1.49, high: 39.49, mode: absolute, round: true, min: 0, max: 40}
  - {name: torque_constant, path: plant.torque_constant_scale, nominal: 1, dist: normal, sigma: 0.05}
  - {name: encoder_noise_counts, path: plant.encoder_noise_counts, nominal: 0, dist: uniform, low: 0, high: 10, mode: absolute}
metrics: [wall_penetration_max_m, wall_force_max_N, passivity_excess_J, peak_torque_Nm]
thresholds: {wall_penetration_max_m: 0.015}
