why: a velocity that is not finite would carry a bubble to NaN
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {flow: {grid: {file: currents.npy, low: [-1, -1, -1], high: [1, 1, 1]}}}
files:
  currents.npy: {array: [2, 2, 2, 3], value: .nan}
exit: 2
message: "holds a velocity that is not finite"
