name: teach_replay
description: Teach three poses by hand in collaborative mode, replay them in task mode.
controller:
  collaborative_damping: [2.0, 0.05]
phases:
  - name: teach
    mode: collaborative
    duration_s: 6.0
    record_at_s: [1.9, 3.9, 5.9]
    operator:
      type: hand
      stiffness_N_per_m: 400
      damping_Ns_per_m: 25
      path:
        - {offset_m: [0.06, 0.0, 0.0], duration_s: 1.5}
        - {offset_m: [0.06, 0.0, 0.0], duration_s: 0.5}
        - {offset_m: [0.0, 0.06, 0.04], duration_s: 1.5}
        - {offset_m: [0.0, 0.06, 0.04], duration_s: 0.5}
        - {offset_m: [-0.05, -0.03, -0.03], duration_s: 1.5}
        - {offset_m: [-0.05, -0.03, -0.03], duration_s: 0.5}
  - name: home
    mode: task
    duration_s: 2.0
    trajectory:
      - move: {duration_s: 1.5}
      - hold: 0.5
  - name: replay
    mode: task
    duration_s: 6.0
    trajectory:
      - replay: {segment_duration_s: 1.0, hold_s: 1.0}
assertions:
  replay_error_max_m: {max: 0.005}
  fault_ticks: {max: 0}
