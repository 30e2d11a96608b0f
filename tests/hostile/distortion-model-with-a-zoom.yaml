why: a lens model's coefficients are for one focal length, and a zoom changes it every frame
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    resolution: [64, 36]
    camera:
      keys:
        - {frame: 1, position: [0, 0, 14], target: [0, 0, 0], focal_length: 35}
        - {frame: 3, position: [0, 0, 14], target: [0, 0, 0], focal_length: 70}
  output: {distortion: {k1: -0.05}}
exit: 2
message: "output.distortion: a lens model's coefficients hold for one focal length, and the shot zooms"
