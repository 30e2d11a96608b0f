why: a moving camera that starts inside a bubble sees only the bubble's inside
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 1}]}
  render:
    resolution: [32, 18]
    camera:
      keys:
        - {frame: 1, position: [0, 0, 0.2], target: [0, 0, -5]}
        - {frame: 3, position: [0, 0, 10], target: [0, 0, 0]}
exit: 2
message: "render.camera: at frame 1 the camera stands inside bubble"
