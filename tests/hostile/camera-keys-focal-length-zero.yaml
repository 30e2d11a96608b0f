why: a key's focal length of 0 is no lens
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    camera:
      keys:
        - {frame: 1, position: [0, 0, 14], target: [0, 0, 0], focal_length: 0}
        - {frame: 3, position: [0, 0, 14], target: [0, 0, 0], focal_length: 50}
exit: 2
message: "render.camera.keys[0].focal_length: Input should be greater than 0"
