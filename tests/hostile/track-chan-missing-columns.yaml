why: a .chan line without its rotation columns cannot place the camera
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.chan, focus_distance: 10}}
files:
  shot.chan: |
    1 0 0 10 0 0 0
    2 0 0 10
exit: 2
message: "line 2 has 4 columns, a .chan line has 7"
