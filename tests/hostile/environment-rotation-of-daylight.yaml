why: realistic mode's daylight, laid out from the camera's view, was turned by a rotation it cannot take
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    environment: {rotation: 90}
exit: 2
message: "render.environment.rotation: rotation turns an image environment; 'daylight' (the mode's default) light"
