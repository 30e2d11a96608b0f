why: a water type Jerlov did not define has no attenuation to take
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    water: {type: "4C"}
exit: 2
message: "render.water.type: Input should be 'I', 'IA', 'IB', 'II', 'III', '1C', '3C', '5C', '7C' or '9C'"
