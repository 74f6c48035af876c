# Fig. 5 by hand (collaborative mode, K = 0): the operator's hand (a spring-damper on the handle's
# position and a wrist holding its orientation, turned along the path) takes the platform to a 90 deg
# tilt, lets go for 2 s, brings it back, takes it to a 75 deg torsion and lets go for 2 s. After each
# release the platform must stay within 1 deg and 1 mm (drift_*: the phases without an operator).
# Here: the nominal plant, the nominal model. The four variants: collab_fig5{,_fitted,_asbuilt,_asbuilt_fitted}.yaml.
name: collab_fig5
description: "Fig. 5 by hand: 90 deg tilt, release, 75 deg torsion, release; the nominal plant, the nominal model."
phases:
  - name: tilt
    mode: collaborative
    duration_s: 4.0
    operator:
      type: hand
      stiffness_N_per_m: 300
      damping_Ns_per_m: 20
      wrist_stiffness_Nm_per_rad: 20
      wrist_damping_Nms_per_rad: 1.0
      path:
        - {offset_m: [0, 0, 0], rotation_deg: [0, 90, 0], duration_s: 3.0}
        - {offset_m: [0, 0, 0], rotation_deg: [0, 90, 0], duration_s: 1.0}
  - name: released_tilt
    mode: collaborative
    duration_s: 2.0
  - name: back
    mode: collaborative
    duration_s: 4.0
    operator:
      type: hand
      stiffness_N_per_m: 300
      damping_Ns_per_m: 20
      wrist_stiffness_Nm_per_rad: 20
      wrist_damping_Nms_per_rad: 1.0
      path:
        - {offset_m: [0, 0, 0], rotation_deg: [0, -90, 0], duration_s: 3.0}
        - {offset_m: [0, 0, 0], rotation_deg: [0, -90, 0], duration_s: 1.0}
  - name: torsion
    mode: collaborative
    duration_s: 4.0
    operator:
      type: hand
      stiffness_N_per_m: 300
      damping_Ns_per_m: 20
      wrist_stiffness_Nm_per_rad: 20
      wrist_damping_Nms_per_rad: 1.0
      path:
        - {offset_m: [0, 0, 0], rotation_deg: [0, 0, 75], duration_s: 3.0}
        - {offset_m: [0, 0, 0], rotation_deg: [0, 0, 75], duration_s: 1.0}
  - name: released_torsion
    mode: collaborative
    duration_s: 2.0
assertions:
  drift_max_m: {max: 0.001}
  drift_rotation_max_deg: {max: 1.0}
  fault_ticks: {max: 0}
