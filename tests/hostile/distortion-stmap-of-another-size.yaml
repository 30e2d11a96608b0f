why: an STMap of another size than the frame would distort some pixels from nowhere
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18]}
  output: {distortion: {stmap: lens.exr}}
files:
  lens.exr: {image: [64, 36]}
exit: 2
message: "output.distortion.stmap: STMap"
