why: a still camera's position beside keys that animate it, two answers to where the camera is
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    camera:
      position: [0, 0, 10]
      keys: [{frame: 1, position: [0, 0, 12], target: [0, 0, 0]}]
exit: 2
message: "give one of position and target, keys or track, not ['position', 'keys']"
