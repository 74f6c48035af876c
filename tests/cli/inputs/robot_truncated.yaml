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
  joint_torque_limit_Nm: 10.0   # '~10 Nm' used for the acceleration checks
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

links:   # moving-link masses: used in g (Sec. V), NOT in M or C (eq. 1