# The same without the links' weight in g: the robot visibly sinks (the assertion is that it does).
name: collab_drift_no_links
description: Collaborative mode without interaction for 10 s, links left out of g (the robot drifts).
controller:
  include_link_gravity: false
phases:
  - name: still
    mode: collaborative
    duration_s: 10.0
assertions:
  drift_max_m: {min: 0.005}
