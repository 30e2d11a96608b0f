why: a focal length of 0 is a field of view of 180 degrees, which no pinhole has
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {camera: {focal_length: 0}}
exit: 2
message: "render.camera.focal_length"
