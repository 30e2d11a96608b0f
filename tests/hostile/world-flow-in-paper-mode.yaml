why: paper mode's units are the paper's per step, and a current is in metres per second
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  world: {flow: {uniform: [0.1, 0, 0]}}
exit: 2
message: "world.flow: the water's motion is in metres per second: it needs simulation.mode: realistic"
