why: a negative depth puts the bubbles above the water's surface, where daylight is not attenuated
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    water: {depth: -1}
exit: 2
message: "render.water.depth: Input should be greater than or equal to 0"
