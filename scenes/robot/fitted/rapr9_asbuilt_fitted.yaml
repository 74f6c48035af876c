# Fitted by `rapr fit dynamics out/fit/excite_asbuilt --robot scenes/robot/fitted/rapr9_asbuilt_calibrated.yaml`.
# Geometry, limits, gains: the nominal file's. Inertial values and per-joint friction fitted
# (held parameters at nominal; see fit.md). Torque offsets are in fit.json only.
environment:
  gravity_vector_mps2: [0, 0, -9.81]

platform:
  spherical_joint_centres_body_m: [[0.09, 0, 0], [-0.045, 0.077942286341, 0], [-0.045, -0.077942286341, 0]]
  mass_kg: 0.6
  inertia_about_com_body_kgm2: [[0.001930672363099211, 6.252521617711222e-05, 1.4631099934902993e-05], [6.252521617711222e-05, 0.0021670061117856827, 5.192374179735565e-05], [1.4631099934902993e-05, 5.192374179735565e-05, 0.0033447332593909704]]
  spherical_joint_max_angle_deg: 150

actuation:
  joint_side_inertia_kgm2: 0.025929775900379495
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

payload:
  mass_kg: 0.3323324235294498
  com_body_m: [0.017988226773547906, 0.011904404557863088, 0.0316527226448606]
  inertia_about_com_body_kgm2: [[1.107774745098166e-06, 0, 0], [0, 1.107774745098166e-06, 0], [0, 0, 1.107774745098166e-06]]

links:
  crank_mass_kg: [0.288557885679516, 0.1678598025054473, 0.16093297055112352]
  crank_com_fraction_unitless: [0.5, 0.5, 0.5]
  crank_inertia_about_axis_kgm2: [0.004805420097201477, 0.0017972473274552798, 0.001805]
  distal_link_mass_kg: 0.25
  distal_link_inertia_perp_com_kgm2: 0.0020905716736558198
  distal_link_com_fraction_from_u_joint_unitless: 0.5347224326344024
  rod_mass_kg: [0.08, 0.08]
  rod_com_fraction_from_crank_unitless: [0.5018468051328757, 0.528434002103476]
  rod_inertia_perp_com_kgm2: [0.0007098809197580861, 0.0004712393872269116]

legs:
  - name: leg1
    actuated_joints:
      - name: q11
        pivot_position_m: [0.24, 0, 0.1]
        axis_unit_vector_unitless: [0, -1, 0]
        crank_vector_at_zero_m: [0.22, 0, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.057589413034762095, viscous_Nms_per_rad: 0.01462160925020667}
        encoder_zero_offset_rad: 0.0020974412660948356
      - name: q12
        pivot_position_m: [0.207101007166, 0.046984631039, 0.1]
        axis_unit_vector_unitless: [0.9396926207858127, -0.34202014332593184, 0]
        crank_vector_at_zero_m: [0.064983827232, 0.178541597949, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.10955920231667535, viscous_Nms_per_rad: 0.036496884366968046}
        encoder_zero_offset_rad: -0.001399623666282708
      - name: q13
        pivot_position_m: [0.207101007166, -0.046984631039, 0.1]
        axis_unit_vector_unitless: [-0.9396926207858127, -0.34202014332593184, 0]
        crank_vector_at_zero_m: [0.064983827232, -0.178541597949, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.04305800086701586, viscous_Nms_per_rad: 0.02410849019023722}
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
        friction: {coulomb_Nm: 0.08835087392896337, viscous_Nms_per_rad: 0.03826720402229371}
        encoder_zero_offset_rad: -0.0027205707536590473
      - name: q22
        pivot_position_m: [-0.144240387651, 0.155862417836, 0.1]
        axis_unit_vector_unitless: [-0.1736481776670335, 0.9848077530121899, 0]
        crank_vector_at_zero_m: [-0.187113473072, -0.032993153757, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.06490102893824877, viscous_Nms_per_rad: 0.018676774536015135}
        encoder_zero_offset_rad: 0.0015929895548354334
      - name: q23
        pivot_position_m: [-0.062860619516, 0.202847048875, 0.1]
        axis_unit_vector_unitless: [0.7660444431187603, -0.6427876096867989, 0]
        crank_vector_at_zero_m: [0.12212964584, 0.145548444193, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.11721156056034358, viscous_Nms_per_rad: 0.030619867067648993}
        encoder_zero_offset_rad: -0.0005313333662849919
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]
    rod_length_m: [0.33, 0.33]
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.376729558423942, 0.6525147359038995, -0.6574947598558988]
  - name: leg3
    actuated_joints:
      - name: q31
        pivot_position_m: [-0.12, -0.207846096908, 0.1]
        axis_unit_vector_unitless: [-0.866025403784329, 0.50000000000019, 0]
        crank_vector_at_zero_m: [-0.11, -0.190525588833, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.04050681474002948, viscous_Nms_per_rad: 0.03484931006193747}
        encoder_zero_offset_rad: 0.0028887193605939606
      - name: q32
        pivot_position_m: [-0.062860619516, -0.202847048875, 0.1]
        axis_unit_vector_unitless: [-0.7660444431187603, -0.6427876096867989, 0]
        crank_vector_at_zero_m: [0.12212964584, -0.145548444193, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.09686837270299868, viscous_Nms_per_rad: 0.01963456329189096}
        encoder_zero_offset_rad: -0.00220771105931244
      - name: q33
        pivot_position_m: [-0.144240387651, -0.155862417836, 0.1]
        axis_unit_vector_unitless: [0.1736481776670335, 0.9848077530121899, 0]
        crank_vector_at_zero_m: [-0.187113473072, 0.032993153757, 0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
        friction: {coulomb_Nm: 0.0817410110604669, viscous_Nms_per_rad: 0.013258600739448843}
        encoder_zero_offset_rad: 0.0010943341521451838
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]
    rod_length_m: [0.33, 0.33]
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.376729558423942, -0.6525147359038995, -0.6574947598558988]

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
