name: bad_scene
scene: scene_malformed.xml
phases:
  - name: still
    mode: collaborative
    duration_s: 0.01
