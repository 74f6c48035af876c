name: nan_scene
scene: scene_nan.xml
phases:
  - name: still
    mode: collaborative
    duration_s: 0.01
