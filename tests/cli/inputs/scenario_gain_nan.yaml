name: gain_nan
controller:
  include_link_gravity: .nan
phases:
  - name: still
    mode: collaborative
    duration_s: 0.01
