why: a barrel distortion this strong at 90 degrees folds the frame's corners over themselves
scene: |
  version: 1
  frames: {count: 1}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [64, 36], camera: {fov: 90, position: [0, 0, 9]}}
  output: {distortion: {k1: -0.2}}
exit: 2
message: "output.distortion: no undistorted point shows at"
