# Joint 1's encoder freezes in a move that hardly turns it (1.3 mrad in the rest of the run):
# the consistency monitor does not trip (its peak residual stays below the threshold) and the
# frozen reading costs under 1 mm of pose.
name: fault_encoder_freeze_still
description: An encoder freezes on a joint the move hardly turns; below the monitor, harmless.
drives: canopen
phases:
  - name: move
    mode: task
    duration_s: 1.0
    trajectory:
      - move: {offset_m: [0.03, 0, 0], duration_s: 0.6}
      - hold: 0.4
faults:
  - {at_s: 0.3, kind: encoder_freeze, target: joint:1, expect: 'below the monitor (the joint hardly moves): rides through, pose error < 1 mm'}
assertions:
  fault_detected: {max: 0}
  fault_parity_peak_ratio: {max: 1}
  tracking_error_max_m: {max: 0.005}
  fk_error_max_m: {max: 0.001}
