why: realistic mode's daylight over a plate, laid out from the camera's view, was turned by a rotation it cannot take
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    background: plate.exr
    environment: {rotation: 90}
files:
  plate.exr: {image: [8, 8], value: 0.3}
exit: 2
message: "render.environment.rotation: rotation turns an image environment; 'daylight' (the mode's default) light"
