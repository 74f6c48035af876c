# Collaborative drift vs gravity-model error: the controller keeps the nominal rapr9 model (its g
# uses the nominal link, platform and payload masses) while the plant's masses, the links' COM and a
# tool payload the model does not know are sampled; the joints' Coulomb friction (which holds the
# robot against the model's error) is sampled too. Metric: drift in 10 s (assertion: <= 1 mm).
name: collab_drift_gravity
description: Collaborative mode, 10 s, no interaction; plant masses, link COM, unknown payload and joint friction sampled, controller on the nominal model.
scenario: ../scenarios/collab_drift.yaml
samples: 120
seed: 2024
sampling: lhs
fixed:
  robot:
    # A payload block the sweep varies (the nominal robot has none; 1 mg = none).
    payload: {mass_kg: 1.0e-6, com_body_m: [0, 0, 0.03], inertia_about_com_body_kgm2: [[1.0e-9, 0, 0], [0, 1.0e-9, 0], [0, 0, 1.0e-9]]}
plant:
  # Mass errors, one draw per link kind for all nine legs' links; inertias scale with the masses.
  - {name: crank_mass, paths: [links.crank_mass_kg, links.crank_inertia_about_axis_kgm2], dist: normal, sigma: 0.15}
  - {name: distal_mass, paths: [links.distal_link_mass_kg, links.distal_link_inertia_perp_com_kgm2], dist: normal, sigma: 0.15}
  - {name: rod_mass, paths: [links.rod_mass_kg, links.rod_inertia_perp_com_kgm2], dist: normal, sigma: 0.15}
  - {name: platform_mass, paths: [platform.mass_kg, platform.inertia_about_com_body_kgm2], dist: normal, sigma: 0.10}
  - {name: payload_kg, path: payload.mass_kg, dist: uniform, low: 0, high: 0.15, mode: absolute}
  - {name: distal_com, path: links.distal_link_com_fraction_from_u_joint_unitless, dist: normal, sigma: 0.05, mode: absolute}
  - {name: coulomb, path: "legs[*].actuated_joints[*].friction.coulomb_Nm", nominal: 0.08, dist: lognormal, sigma: 0.3}
  - {name: encoder_offset, path: "legs[*].actuated_joints[*].encoder_zero_offset_rad", nominal: 0, dist: normal, sigma: 0.001, mode: absolute}
metrics: [drift_max_m, peak_torque_Nm, fault_ticks]
thresholds: {drift_max_m: 0.001}
