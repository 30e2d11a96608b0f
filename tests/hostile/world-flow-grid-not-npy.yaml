why: a text file named .npy is not a NumPy array
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {flow: {grid: {file: currents.npy, low: [-1, -1, -1], high: [1, 1, 1]}}}
files:
  currents.npy: "0.1 0.2 0.3\n"
exit: 2
message: "cannot be read as a NumPy array"
