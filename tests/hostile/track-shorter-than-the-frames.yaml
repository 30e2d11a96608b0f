why: a camera track that ends before the sequence does would leave frames without a camera
scene: |
  version: 1
  frames: {count: 5}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.chan, focus_distance: 10}}
files:
  shot.chan: |
    1 0 0 10 0 0 0 30
    2 0.1 0 10 0 0 0 30
    3 0.2 0 10 0 0 0 30
exit: 2
message: "render.camera.track: 'shot.chan' lacks 2 of the shot's frames 1-5 (the first: 4)"
