# Soak (tests/cli/soak_test.sh, ctest label soak): a collaborative hold of one simulated hour
# (7.2 M ticks; not in CI: README) with the links' weight compensated, no operator. The robot must stay put, the
# closure error stay bounded and no drive fault; the test script checks resident memory and log size.
name: soak_hold_1h
description: Collaborative hold for 3600 s (the hour soak), links in g.
controller:
  include_link_gravity: true
phases:
  - name: hold
    mode: collaborative
    duration_s: 3600.0
assertions:
  drift_max_m: {max: 0.001}
  closure_violation_max_m: {max: 1.0e-5}
  fault_ticks: {max: 0}
