why: a .npy of Python objects is a pickle, which runs code when loaded
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {flow: {grid: {file: currents.npy, low: [-1, -1, -1], high: [1, 1, 1]}}}
files:
  currents.npy: {objects: 3}
exit: 2
message: "cannot be read as a NumPy array"
