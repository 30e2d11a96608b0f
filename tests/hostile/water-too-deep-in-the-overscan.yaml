why: water the plate's frame sees through, but not the overscan's far corners, found before anything is written
scene: |
  version: 1
  frames: {count: 1}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render:
    resolution: [32, 18]
    overscan: 200
    camera: {position: [0, 0, 10000]}
    water: {absorption: true}
exit: 2
message: "render.water.absorption: the plate is"
