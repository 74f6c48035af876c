# The sweep tests' tiny sweep: 8 samples of a 0.4 s scenario, every kind of parameter once.
name: tiny
description: 8 samples of a short collaborative run (tests/sweep).
scenario: short.yaml
samples: 8
seed: 7
sampling: lhs
fixed:
  robot:
    payload: {mass_kg: 1.0e-6, com_body_m: [0, 0, 0.03], inertia_about_com_body_kgm2: [[1.0e-9, 0, 0], [0, 1.0e-9, 0], [0, 0, 1.0e-9]]}
plant:
  - {name: link_mass, paths: [links.crank_mass_kg, links.crank_inertia_about_axis_kgm2, links.distal_link_mass_kg, links.distal_link_inertia_perp_com_kgm2], dist: normal, sigma: 0.3}
  - {name: payload_kg, path: payload.mass_kg, dist: uniform, low: 0, high: 0.3, mode: absolute}
  - {name: coulomb, path: "legs[*].actuated_joints[*].friction.coulomb_Nm", nominal: 0.08, dist: lognormal, sigma: 0.3}
  - {name: viscous, path: "legs[*].actuated_joints[*].friction.viscous_Nms_per_rad", nominal: 0.02, dist: lognormal, sigma: 0.3}
  - {name: enc, path: "legs[0].actuated_joints[*].encoder_zero_offset_rad", nominal: 0, dist: normal, sigma: 0.002, mode: absolute, per_element: true}
bench:
  - {name: latency, path: plant.drive_latency_cycles, nominal: 1, dist: uniform, low: -1, high: 4, mode: absolute, round: true, min: 0}
  - {name: kt, path: plant.torque_constant_scale, nominal: 1, dist: normal, sigma: 0.05}
  - {name: noise, path: plant.encoder_noise_counts, nominal: 0, dist: uniform, low: 0, high: 5, mode: absolute}
