why: a zoom keyed on some keys only leaves the others' focal length to guess
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    camera:
      keys:
        - {frame: 1, position: [0, 0, 14], target: [0, 0, 0], focal_length: 35}
        - {frame: 3, position: [0, 0, 14], target: [0, 0, 0]}
exit: 2
message: "keys: give focal_length on every key or on none"
