why: paper mode's units are the paper's per step, and turbulence is in metres per second
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  world: {flow: {turbulence: {speed: 0.1, scale: 0.01}}}
exit: 2
message: "world.flow: the water's motion is in metres per second: it needs simulation.mode: realistic"
