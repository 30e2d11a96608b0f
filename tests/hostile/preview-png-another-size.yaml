why: a frame of another size than the others stopped the movie half written
args: [scene.yaml, --stage, preview, --frames, "1"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18]}
  output: {directory: out}
files:
  out/bubbles.0001.png: {image: [8, 8], value: 0.5}
exit: 2
message: "8x8 pixels, the scene renders 32x18"
