why: a pinhole has no focus to pull, so keyed focus distances would be ignored
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    camera:
      keys:
        - {frame: 1, position: [0, 0, 14], target: [0, 0, 0], focus_distance: 12}
        - {frame: 3, position: [0, 0, 14], target: [0, 0, 0], focus_distance: 16}
exit: 2
message: "keys: a focus pull needs a lens: give aperture or f_stop"
