name: collab_push_slow
description: Slow sinusoidal push (0.25 Hz, 2 N, cosine so that the platform oscillates about its start) along x in collaborative mode.
controller:
  collaborative_damping: [2.0, 0.05]
phases:
  - name: push
    mode: collaborative
    duration_s: 12.0
    operator: {type: sinusoid, axis: x, amplitude_N: 2.0, frequency_hz: 0.25, phase_deg: 90}
assertions:
  force_velocity_phase_deg: {min: -35, max: 35}
  passivity_excess_J: {max: 0.01}
  fault_ticks: {max: 0}
