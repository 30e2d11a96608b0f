why: a focus pull on the keys and a focus distance for the camera say the same thing twice
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    camera:
      aperture: 0.2
      focus_distance: 14
      keys:
        - {frame: 1, position: [0, 0, 14], target: [0, 0, 0], focus_distance: 12}
        - {frame: 3, position: [0, 0, 14], target: [0, 0, 0], focus_distance: 16}
exit: 2
message: "give focus_distance on the keys or focus_distance for the camera, not both"
