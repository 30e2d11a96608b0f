why: a water type and the water's own attenuation are two answers to one question
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    water: {type: IB, attenuation: [0.3, 0.07, 0.03]}
exit: 2
message: "render.water: give a water type or its attenuation, not both"
