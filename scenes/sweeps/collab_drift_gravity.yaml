# Collaborative drift vs gravity-model error: the controller keeps the nominal rapr9 model (its g
# uses the nominal link and platform masses) while the plant's moving masses are all off by one
# factor (the gravity-model error, +-10 %), a small tool payload the model does not know is added,
# the distal links' COM moves, and the joints' Coulomb friction (what holds the robot against the
# model's error) varies. Metric: the drift in 10 s (the scenario's assertion: <= 1 mm).
name: collab_drift_gravity
description: Collaborative mode, 10 s, no interaction; the plant's link and platform masses off by one factor (+-10 %), unknown payload, link COM and joint friction sampled; controller on the nominal model.
scenario: ../scenarios/collab_drift.yaml
samples: 120
seed: 2024
sampling: lhs
fixed:
  robot:
    # A payload block the sweep varies (the nominal robot has none; 1 mg = none).
    payload: {mass_kg: 1.0e-6, com_body_m: [0, 0, 0.03], inertia_about_com_body_kgm2: [[1.0e-9, 0, 0], [0, 1.0e-9, 0], [0, 0, 1.0e-9]]}
plant:
  # One factor for every moving mass (inertias scale with their masses): the gravity-model error.
  - name: mass_error
    paths: [links.crank_mass_kg, links.crank_inertia_about_axis_kgm2, links.distal_link_mass_kg,
            links.distal_link_inertia_perp_com_kgm2, links.rod_mass_kg, links.rod_inertia_perp_com_kgm2,
            platform.mass_kg, platform.inertia_about_com_body_kgm2]
    dist: uniform
    low: -0.10
    high: 0.10
  - {name: payload_kg, path: payload.mass_kg, dist: uniform, low: 0, high: 0.03, mode: absolute}
  - {name: distal_com, path: links.distal_link_com_fraction_from_u_joint_unitless, dist: normal, sigma: 0.01, mode: absolute}
  - {name: coulomb, path: "legs[*].actuated_joints[*].friction.coulomb_Nm", nominal: 0.08, dist: lognormal, sigma: 0.3}
metrics: [drift_max_m, peak_torque_Nm]
thresholds: {drift_max_m: 0.001}
