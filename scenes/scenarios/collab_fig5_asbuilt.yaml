# Fig. 5 by hand (collaborative mode, K = 0): the operator's hand (a spring-damper on the handle's
# position and a wrist holding its orientation, turned along the path) takes the platform to a 90 deg
# tilt, lets go for 2 s, brings it back, takes it to a 75 deg torsion and lets go for 2 s. After each
# release the platform must stay within 1 deg and 1 mm (drift_*: the phases without an operator).
# Here: the as-built plant, the nominal model. The four variants: collab_fig5{,_fitted,_asbuilt,_asbuilt_fitted}.yaml.
name: collab_fig5_asbuilt
description: "Fig. 5 by hand: 90 deg tilt, release, 75 deg torsion, release; the as-built plant, the nominal model."
plant: {robot_file: ../robot/asbuilt/rapr9_asbuilt.yaml}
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
# Expected to FAIL the 1 mm / 1 deg hold: the nominal model does not know the as-built robot's 0.3 kg tool and heavier links: about 3 N of weight
# is left uncompensated, the released platform falls (0.34 m, 121 deg measured). The assertion is that it
# does; collab_fig5_asbuilt_fitted.yaml is the same with the fitted model.
assertions:
  drift_max_m: {min: 0.01}
  fault_ticks: {max: 0}
