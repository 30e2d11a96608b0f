why: light made from the plate is laid out from the camera's view; a rotation would turn it off the plate
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    environment: {image: plate, rotation: 10}
exit: 2
message: "render.environment.rotation: rotation turns an image environment; 'plate' light is laid out"
