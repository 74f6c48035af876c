# The plant side for an external CANopen master (tests/extmaster): no operator, the robot at home.
# The external master's SYNCs advance the physics (`rapr plant --clock sync`) or the wall clock
# does (`--clock wall`); the run ends when the master stops the nodes (NMT Stop), at the latest
# after 120 s. The controller fields of the phase are the external master's business.
name: extmaster_hold
description: The robot at home for an external CANopen master (gravity compensation, quick stop).
drives: canopen
phases:
  - name: external
    mode: collaborative
    duration_s: 120
