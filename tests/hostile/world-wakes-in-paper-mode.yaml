why: a wake's model is in metres and seconds, which paper mode's units are not
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  world: {flow: {wakes: true}}
exit: 2
message: "world.flow: the water's motion is in metres per second: it needs simulation.mode: realistic"
