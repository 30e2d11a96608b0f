why: obstacles are solids in metres, and paper mode's bubbles are in its own units per step
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  world: {obstacles: [{file: rock.obj}]}
exit: 2
message: "world.obstacles: an obstacle is a solid in metres: it needs simulation.mode: realistic"
