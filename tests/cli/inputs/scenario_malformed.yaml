name: bad
phases:
  - name: still
    mode: collaborative
    duration_s: [1.0
