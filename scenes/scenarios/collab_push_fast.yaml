# Collaborative mode, a fast sinusoidal push (Fig. 9): the force is in phase with the acceleration
# (inertia dominates: the force leads the velocity by nearly 90 deg).
name: collab_push_fast
description: Fast sinusoidal push (6 Hz, 6 N) along x in collaborative mode; fits m and d of Y(s) = 1/(ms + d).
controller:
  collaborative_damping: [2.0, 0.05]
phases:
  - name: push
    mode: collaborative
    duration_s: 3.0
    operator: {type: sinusoid, axis: x, amplitude_N: 6.0, frequency_hz: 6.0}
assertions:
  force_velocity_phase_deg: {min: 55, max: 100}
  admittance_mass_kg: {min: 0.5, max: 20}
  passivity_excess_J: {max: 0.01}
  fault_ticks: {max: 0}
