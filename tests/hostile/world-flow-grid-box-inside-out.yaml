why: a grid box whose high corner lies below its low one holds no water
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {flow: {grid: {file: currents.npy, low: [1, -1, -1], high: [-1, 1, 1]}}}
files:
  currents.npy: {array: [2, 2, 2, 3]}
exit: 2
message: "high must lie above low on every axis"
