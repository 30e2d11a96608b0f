why: an output named like one frame of the plate sequence would overwrite the footage
args: [scene.yaml, --frames, "1"]
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], background: plates/shot.####.png}
  output: {directory: plates, name: "shot.####", formats: [png], meshes: false}
files:
  plates/shot.0001.png: {image: [32, 18]}
  plates/shot.0002.png: {image: [32, 18]}
exit: 2
message: "is an output of this run and one of its inputs (the plate)"
