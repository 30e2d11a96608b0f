why: an STMap and a lens model both would say two things of one lens
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  output: {distortion: {stmap: lens.exr, k1: -0.1}}
exit: 2
message: "give an stmap or coefficients, not both"
