# Collaborative mode with a spring-damper hand that leads the handle along a path and lets go.
name: collab_hand
description: A hand (300 N/m, 20 N s/m) guides the platform 8 cm in x and 5 cm up, then releases it.
controller:
  collaborative_damping: [2.0, 0.05]
phases:
  - name: guide
    mode: collaborative
    duration_s: 3.0
    operator:
      type: hand
      stiffness_N_per_m: 300
      damping_Ns_per_m: 20
      path:
        - {offset_m: [0.08, 0, 0.05], duration_s: 2.0}
        - {offset_m: [0.08, 0, 0.05], duration_s: 1.0}
  - name: released
    mode: collaborative
    duration_s: 2.0
assertions:
  max_horizontal_offset_m: {min: 0.06}
  drift_max_m: {max: 0.002}
  passivity_excess_J: {max: 0.01}
  fault_ticks: {max: 0}
