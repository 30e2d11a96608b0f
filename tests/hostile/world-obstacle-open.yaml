why: a single triangle bounds no solid, so a bubble could go round into it
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {obstacles: [{file: sheet.obj}]}
files:
  sheet.obj: |
    v 0 0.01 0
    v 0.01 0.01 0
    v 0 0.01 0.01
    f 1 2 3
exit: 2
message: "world.obstacles[0].file: 'sheet.obj' is not closed: 3 edges border one face"
