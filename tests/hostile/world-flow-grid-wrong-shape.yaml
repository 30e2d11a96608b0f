why: a velocity grid needs three components at each node
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {flow: {grid: {file: currents.npy, low: [-1, -1, -1], high: [1, 1, 1]}}}
files:
  currents.npy: {array: [4, 4, 4, 2]}
exit: 2
message: "holds an array of shape (4, 4, 4, 2), not (nx, ny, nz, 3) with nx, ny, nz >= 2"
