why: a .chan track says where the camera is, not how far the bubbles and the plate are
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.chan}}
files:
  shot.chan: |
    1 0 0 10 0 0 0 30
    2 0 0 10 0 0 0 30
exit: 2
message: "render.camera.track: gives no focus distance: give render.camera.focus_distance"
