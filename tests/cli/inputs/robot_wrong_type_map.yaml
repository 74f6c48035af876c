# rapr9 — reference parameters of the 3 x RU/2-RUS redundantly actuated parallel robot.
# The mechanism reading, frames and conventions are described in README.md beside this file.
# Units are in every key name; angles in rad unless the key says deg.
#
# FRAMES
#  base frame R_f: origin at the centre of the base plane, z up; gravity = -z.
#  leg i sits at azimuth psi_i = 0, 120, 240 deg about z (behind S_i at home).
#  platform body frame R_b = (P, x, y, z): P = platform centre of mass (eq. 11 assumption),
#  x from P towards S_1, z normal to the S_1 S_2 S_3 plane (right-handed, S_i counter-clockwise).
#  pose (p, R): R maps body to base coordinates, s_i = p + R u_i (eq. 1).
#  quaternions (w, x, y, z), Hamilton convention.  Angles in rad unless the key says deg.
#
# ACTUATED JOINT (crank) MODEL, all nine in base coordinates:
#  P(q) = pivot + cos(q) c0 + sin(q) (axis x c0),  c0 = crank_vector_at_zero (perpendicular
#  to axis; |c0| = crank length).  Here q = 0 is a horizontal crank pointing away from its
#  leg's vertical axis and q > 0 lifts the crank.  Joint 1 of each leg is the RU chain
#  (P = universal joint centre B), joints 2 and 3 the RUS chains (P = rod universal joint C_j).
#  Distal link: B -> S (spherical joint centre), length distal_link_length_m.  Rod j has its
#  spherical joint E_j on the distal link axis at distance e_j from B; |E_j - C_j| = rod_length.
#  ik_branch_sign: q = atan2(beta, alpha) + sign * acos(...)  (= -sign of K_li diagonal entry).
#  fk_assembly_mode_sign = sign(det J_li) = sign(d . ((B-C_2) x (B-C_3))).

environment:
  gravity_vector_mps2: [0.0, 0.0, -9.81]   # base frame

platform:
  # u_i of eq. (1), body frame; equilateral, radius = design.platform_radius_m
  spherical_joint_centres_body_m: [[0.09, 0.0, 0.0], [-0.045, 0.077942286341, 0.0], [-0.045, -0.077942286341, 0.0]]
  mass_kg: 0.6   # 3D-printed plate + handle + 3 spherical joints (estimate)
  inertia_about_com_body_kgm2: [[0.0018, 0, 0], [0, 0.0018, 0], [0, 0, 0.0032]]   # body frame, estimate
  spherical_joint_max_angle_deg: 150.0   # +-150 deg (Schreiber & Gosselin joints)

actuation:
  # I_m of eqs. (12)-(16), joint side: rotor * ratio^2 + pulleys
  joint_side_inertia_kgm2: 0.023170588235
  joint_torque_limit_Nm: {a: 1}
  rotor_inertia_kgm2: 0.0051   # SGMCS-05B (= SGM7E-05B) catalogue 51.0e-4
  belt_ratio_unitless: 2.117647058824   # 72/34
  pulley_inertia_joint_side_kgm2: 0.0003   # estimate
  motor_rated_torque_Nm: 5.0
  motor_peak_torque_Nm: 15.0
  joint_rated_torque_Nm: 10.588235294118
  joint_peak_torque_Nm: 31.764705882353

friction:   # joint side, identical for all nine joints; estimates. Plant only: the controller does not model
            # friction (as in the paper); it is what keeps the real robot still in collaborative mode.
  coulomb_Nm: 0.08          # MuJoCo frictionloss
  viscous_Nms_per_rad: 0.02 # MuJoCo damping

links:   # moving-link masses: used in g (Sec. V), NOT in M or C (eq. 16 neglects them);
         # the inertias below are used only by `reference.py accel` as a realism check
  crank_mass_kg: [0.2, 0.15, 0.15]   # [RU proximal link, RUS crank 2, RUS crank 3], same in every leg
  crank_com_fraction_unitless: [0.5, 0.5, 0.5]   # COM = pivot + f (P - pivot)
  crank_inertia_about_axis_kgm2: [0.003226666667, 0.001805, 0.001805]   # uniform bar m l^2 / 3
  distal_link_mass_kg: 0.25   # includes the universal joint (brass)
  distal_link_inertia_perp_com_kgm2: 0.003675   # uniform bar m l^2 / 12
  distal_link_com_fraction_from_u_joint_unitless: 0.5
  rod_mass_kg: [0.08, 0.08]
  rod_com_fraction_from_crank_unitless: [0.5, 0.5]   # COM = C + f (E - C)
  rod_inertia_perp_com_kgm2: [0.000726, 0.000726]   # uniform bar m l^2 / 12

legs:
  - name: leg1
    actuated_joints:
      - name: q11
        pivot_position_m: [0.24, 0.0, 0.1]
        axis_unit_vector_unitless: [0.0, -1.0, 0.0]
        crank_vector_at_zero_m: [0.22, 0.0, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q12
        pivot_position_m: [0.207101007166, 0.046984631039, 0.1]
        axis_unit_vector_unitless: [0.939692620786, -0.342020143326, 0.0]
        crank_vector_at_zero_m: [0.064983827232, 0.178541597949, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q13
        pivot_position_m: [0.207101007166, -0.046984631039, 0.1]
        axis_unit_vector_unitless: [-0.939692620786, -0.342020143326, 0.0]
        crank_vector_at_zero_m: [0.064983827232, -0.178541597949, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]   # e_2, e_3
    rod_length_m: [0.33, 0.33]   # rho_2, rho_3
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [0.753459116849, 0.0, -0.657494759856]   # range measured from this axis
  - name: leg2
    actuated_joints:
      - name: q21
        pivot_position_m: [-0.12, 0.207846096908, 0.1]
        axis_unit_vector_unitless: [0.866025403784, 0.5, 0.0]
        crank_vector_at_zero_m: [-0.11, 0.190525588833, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q22
        pivot_position_m: [-0.144240387651, 0.155862417836, 0.1]
        axis_unit_vector_unitless: [-0.173648177667, 0.984807753012, 0.0]
        crank_vector_at_zero_m: [-0.187113473072, -0.032993153757, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q23
        pivot_position_m: [-0.062860619516, 0.202847048875, 0.1]
        axis_unit_vector_unitless: [0.766044443119, -0.642787609687, 0.0]
        crank_vector_at_zero_m: [0.12212964584, 0.145548444193, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]   # e_2, e_3
    rod_length_m: [0.33, 0.33]   # rho_2, rho_3
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.376729558424, 0.652514735904, -0.657494759856]   # range measured from this axis
  - name: leg3
    actuated_joints:
      - name: q31
        pivot_position_m: [-0.12, -0.207846096908, 0.1]
        axis_unit_vector_unitless: [-0.866025403784, 0.5, 0.0]
        crank_vector_at_zero_m: [-0.11, -0.190525588833, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q32
        pivot_position_m: [-0.062860619516, -0.202847048875, 0.1]
        axis_unit_vector_unitless: [-0.766044443119, -0.642787609687, 0.0]
        crank_vector_at_zero_m: [0.12212964584, -0.145548444193, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
      - name: q33
        pivot_position_m: [-0.144240387651, -0.155862417836, 0.1]
        axis_unit_vector_unitless: [0.173648177667, 0.984807753012, 0.0]
        crank_vector_at_zero_m: [-0.187113473072, 0.032993153757, 0.0]
        ik_branch_sign_unitless: -1
        limits_rad: [-2.094395102393, 3.490658503989]
    distal_link_length_m: 0.42
    rod_attachment_distance_from_u_joint_m: [0.24, 0.26]   # e_2, e_3
    rod_length_m: [0.33, 0.33]   # rho_2, rho_3
    fk_assembly_mode_sign_unitless: 1
    spherical_joint_neutral_axis_body_unitless: [-0.376729558424, -0.652514735904, -0.657494759856]   # range measured from this axis

home:
  position_m: [0.0, 0.0, 0.52]
  quaternion_wxyz_unitless: [1.0, 0.0, 0.0, 0.0]

control:   # eq. (23): K = diag(Kt I3, Kr I3), D = diag(Dt I3, Dr I3); the paper prints 3 I_2
           # for the rotational block of K, read here as 3 I_3 (zeta_rot = mu, unit quaternion part)
  K_translational_N_per_m: 600.0
  K_rotational_Nm: 3.0
  D_translational_Ns_per_m: 2.25
  D_rotational_Nms_per_rad: 0.075

workspace_criteria:
  characteristic_length_m: 0.09   # homogenises rotation columns (= platform radius)
  min_inverse_condition_JlJp_homogenized_unitless: 0.05
  min_transmission_sine_unitless: 0.2   # |K_li[k,k]| / crank length
  min_interleg_link_distance_m: 0.04   # axis-to-axis, links of different legs (~20 mm radii)
  min_link_platform_distance_m: 0.02   # links vs platform triangle (own distal link: from 40 mm below S_i)
  u_joint_max_lateral_deg: 60.0   # U joints: 1st axis // crank axis (free hinge), 2nd axis limited
  rod_spherical_joint_max_deg: 60.0   # rod S joints: cone about the home rod direction (distal-link frame)

design:   # informational: the high-level design values the explicit geometry above was derived from
  leg_azimuth_deg: [0.0, 120.0, 240.0]
  leg_axis_radius_m: 0.19
  crank_pivot_radius_m: 0.05
  crank_pivot_height_m: 0.1
  crank_azimuth_in_leg_deg: [0.0, 70.0, -70.0]
  crank_length_m: [0.22, 0.19, 0.19]
  distal_link_length_m: 0.42
  rod_attachment_m: [0.24, 0.26]
  rod_length_m: [0.33, 0.33]
  platform_radius_m: 0.09
  home_height_m: 0.52
  joint_limit_deg: [-120.0, 200.0]
  platform_mass_kg: 0.6
  platform_inertia_body_kgm2: [[0.0018, 0, 0], [0, 0.0018, 0], [0, 0, 0.0032]]
  rotor_inertia_kgm2: 0.0051
  belt_ratio_unitless: 2.117647058824
  pulley_inertia_joint_side_kgm2: 0.0003
  motor_rated_torque_Nm: 5.0
  motor_peak_torque_Nm: 15.0
  crank_mass_kg: [0.2, 0.15, 0.15]
  distal_link_mass_kg: 0.25
  rod_mass_kg: [0.08, 0.08]
