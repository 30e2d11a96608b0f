why: a file named .usda that is not USD at all must not bring down the run with a traceback
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.usda}}
files:
  shot.usda: "this is not a USD stage\n"
exit: 2
message: "render.camera.track: "
