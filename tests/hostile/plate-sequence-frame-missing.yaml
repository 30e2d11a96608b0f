why: a plate sequence with a frame missing would stop the run part way
scene: |
  version: 1
  frames: {count: 3, shot_start: 1001}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], background: plates/shot.####.png}
files:
  plates/shot.1001.png: {image: [32, 18]}
  plates/shot.1002.png: {image: [32, 18]}
exit: 2
message: "render.background: frame 3's plate (shot frame 1003): image"
