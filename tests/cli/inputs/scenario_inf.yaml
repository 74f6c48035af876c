# Collaborative mode (K = 0, D = 0, gravity compensation with the links' weight), no interaction:
# the robot must stay put; the plant's joint friction is what holds it against the model's errors.
name: collab_drift
description: Collaborative mode without interaction for 10 s, links in g.
controller:
  include_link_gravity: true
phases:
  - name: still
    mode: collaborative
    duration_s: .inf
assertions:
  drift_max_m: {max: 0.001}
  fault_ticks: {max: 0}
