# Calibrated by `rapr fit kinematics out/fit/excite_asbuilt --robot /work/wt-fit/scenes/robot/rapr9.yaml`.
# Encoder zero offsets fitted to the tracker poses; everything else is the --robot file's.
environment:
  gravity_vector_mps2: [0, 0, -9.81]

platform:
  spherical_joint_centres_body_m: [[0.09, 0, 0], [-0.045, 0.077942286341, 0], [-0.045, -0.077942286341, 0]]
  mass_kg: 0.6
  inertia_about_com_body_kgm2: [[0.0018, 0, 0], [0, 0.0018, 0], [0, 0, 0.0032]]
  spherical_joint_max_angle_deg: 150

actuation:
  joint_side_inertia_kgm2: 0.023170588235
  joint_torque_limit_Nm: 10
  rotor_inertia_kgm2: 0.0051
  belt_ratio_unitless: 2.117647058824
  pulley_inertia_joint_side_kgm2: 0.0003
  motor_rated_torque_Nm: 5
  motor_peak_torque_Nm: 15
  joint_rated_torque_Nm: 10.588235294118
  joint_peak_torque_Nm: 31.764705882353

friction:
  coulomb_Nm: 0.08
  viscous_Nms_per_rad: 0.02

links:
  crank_mass_kg: [0.2, 0.15, 0.15]
  crank_com_fraction_unitless: [0.5, 0.5, 0.5]
  crank_inertia_about_axis_kgm2: [0.003226666667, 0.001805, 0.001805]
  distal_link_mass_kg: 0.25
  distal_link_inertia_perp_com_kgm2: 0.003675
  distal_link_com_fraction_from_u_joint_unitless: 0.5
  rod_mass_kg: [0.08, 0.08]
  rod_com_fraction_from_crank_unitless: [0.5, 0.5]
  rod_inertia_perp_com_kgm2: [0.000726, 0.000726]

legs:
  - name: leg1
    actuated_joints:
      - name: q11
        pivot_position_m: [0.24, 0, 0.1]
        axis_unit_vector_unitless: [0, -1, 0]
        crank_vector_at_zero_m: [0.22, 0, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: 0.0020974412660948356
      - name: q12
        pivot_position_m: [0.207101007166, 0.046984631039, 0.1]
        axis_unit_vector_unitless: [0.9396926207858126, -0.3420201433259318, 0]
        crank_vector_at_zero_m: [0.064983827232, 0.178541597949, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: -0.001399623666282708
      - name: q13
        pivot_position_m: [0.207101007166, -0.046984631039, 0.1]
        axis_unit_vector_unitless: [-0.9396926207858126, -0.3420201433259318, 0]
        crank_vector_at_zero_m: [0.064983827232, -0.178541597949, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: 0.0007865730368190641
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]
    rod_length_m: [0.33, 0.33]
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [0.753459116848633, 0, -0.6574947598556797]
  - name: leg2
    actuated_joints:
      - name: q21
        pivot_position_m: [-0.12, 0.207846096908, 0.1]
        axis_unit_vector_unitless: [0.866025403784329, 0.50000000000019, 0]
        crank_vector_at_zero_m: [-0.11, 0.190525588833, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: -0.0027205707536590473
      - name: q22
        pivot_position_m: [-0.144240387651, 0.155862417836, 0.1]
        axis_unit_vector_unitless: [-0.1736481776670335, 0.9848077530121899, 0]
        crank_vector_at_zero_m: [-0.187113473072, -0.032993153757, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: 0.0015929895548354334
      - name: q23
        pivot_position_m: [-0.062860619516, 0.202847048875, 0.1]
        axis_unit_vector_unitless: [0.7660444431187603, -0.6427876096867989, 0]
        crank_vector_at_zero_m: [0.12212964584, 0.145548444193, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: -0.0005313333662849919
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]
    rod_length_m: [0.33, 0.33]
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.37672955842394196, 0.6525147359038994, -0.6574947598558987]
  - name: leg3
    actuated_joints:
      - name: q31
        pivot_position_m: [-0.12, -0.207846096908, 0.1]
        axis_unit_vector_unitless: [-0.866025403784329, 0.50000000000019, 0]
        crank_vector_at_zero_m: [-0.11, -0.190525588833, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: 0.0028887193605939606
      - name: q32
        pivot_position_m: [-0.062860619516, -0.202847048875, 0.1]
        axis_unit_vector_unitless: [-0.7660444431187603, -0.6427876096867989, 0]
        crank_vector_at_zero_m: [0.12212964584, -0.145548444193, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: -0.00220771105931244
      - name: q33
        pivot_position_m: [-0.144240387651, -0.155862417836, 0.1]
        axis_unit_vector_unitless: [0.1736481776670335, 0.9848077530121899, 0]
        crank_vector_at_zero_m: [-0.187113473072, 0.032993153757, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        encoder_zero_offset_rad: 0.0010943341521451838
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]
    rod_length_m: [0.33, 0.33]
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.37672955842394196, -0.6525147359038994, -0.6574947598558987]

home:
  position_m: [0, 0, 0.52]
  quaternion_wxyz_unitless: [1, 0, 0, 0]

control:
  K_translational_N_per_m: 600
  K_rotational_Nm: 3
  D_translational_Ns_per_m: 2.25
  D_rotational_Nms_per_rad: 0.075

workspace_criteria:
  characteristic_length_m: 0.09
  min_inverse_condition_JlJp_homogenized_unitless: 0.05
  min_transmission_sine_unitless: 0.2
  min_interleg_link_distance_m: 0.04
  min_link_platform_distance_m: 0.02
  u_joint_max_lateral_deg: 60
  rod_spherical_joint_max_deg: 60
