# 2 g tracking vs inertia error: the paper's law on the nominal model (M without the links' inertia,
# eq. 16) against a plant whose joint-side (rotor) inertia, platform mass and inertia, link masses and
# inertias and an unknown payload are sampled; plus a 20 ms operator push (disturbance) during the
# z phase. Metric: the tracking error (threshold 20 mm; the nominal run: 17.3 mm).
name: accel_2g_inertia
description: Task-mode 2 g sinusoids in x, y, z; plant inertias sampled, controller on the nominal model; a 20 ms push in the z phase.
scenario: ../scenarios/task_accel_2g.yaml
samples: 120
seed: 2025
sampling: lhs
fixed:
  robot:
    payload: {mass_kg: 1.0e-6, com_body_m: [0, 0, 0.03], inertia_about_com_body_kgm2: [[1.0e-9, 0, 0], [0, 1.0e-9, 0], [0, 0, 1.0e-9]]}
  scenario:
    phases[2].operator: {type: constant, force_N: [0, 0, 0], start_s: 0.5, stop_s: 0.52, wrist_stiffness_Nm_per_rad: 0, wrist_damping_Nms_per_rad: 0}
plant:
  - {name: joint_inertia, path: actuation.joint_side_inertia_kgm2, dist: normal, sigma: 0.10}
  - {name: platform_mass, paths: [platform.mass_kg, platform.inertia_about_com_body_kgm2], dist: normal, sigma: 0.10}
  - {name: link_mass, paths: [links.crank_mass_kg, links.crank_inertia_about_axis_kgm2, links.distal_link_mass_kg, links.distal_link_inertia_perp_com_kgm2, links.rod_mass_kg, links.rod_inertia_perp_com_kgm2], dist: normal, sigma: 0.15}
  - {name: link_inertia, paths: [links.distal_link_inertia_perp_com_kgm2, links.rod_inertia_perp_com_kgm2], dist: lognormal, sigma: 0.2}
  - {name: payload_kg, path: payload.mass_kg, dist: uniform, low: 0, high: 0.3, mode: absolute}
disturbances:
  - {name: push_x_N, path: "phases[2].operator.force_N[0]", dist: normal, sigma: 20, mode: absolute}
metrics: [tracking_error_max_m, tracking_error_rms_m, orientation_error_max_deg, peak_linear_accel_mps2, peak_torque_Nm]
thresholds: {tracking_error_max_m: 0.020}
