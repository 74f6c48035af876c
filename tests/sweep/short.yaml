# A short scenario for the sweep tests: 0.4 s of collaborative mode, links in g.
name: sweep_short
description: 0.4 s collaborative, links in g (sweep tests).
controller:
  include_link_gravity: true
phases:
  - name: still
    mode: collaborative
    duration_s: 0.4
assertions:
  drift_max_m: {max: 0.0005}
  fault_ticks: {max: 0}
