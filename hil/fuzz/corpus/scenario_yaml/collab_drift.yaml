name: collab_drift
description: Collaborative mode without interaction for 10 s, links in g.
controller:
  include_link_gravity: true
phases:
  - name: still
    mode: collaborative
    duration_s: 10.0
assertions:
  drift_max_m: {max: 0.001}
  fault_ticks: {max: 0}
