why: a bubble released inside a solid could never leave it
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {obstacles: [{file: box.obj}]}
files:
  box.obj: |
    v -0.01 -0.01 -0.01
    v -0.01 -0.01 0.01
    v -0.01 0.01 -0.01
    v -0.01 0.01 0.01
    v 0.01 -0.01 -0.01
    v 0.01 -0.01 0.01
    v 0.01 0.01 -0.01
    v 0.01 0.01 0.01
    f 1 2 4
    f 1 4 3
    f 5 7 8
    f 5 8 6
    f 1 5 6
    f 1 6 2
    f 3 4 8
    f 3 8 7
    f 1 3 7
    f 1 7 5
    f 2 6 8
    f 2 8 4
exit: 2
message: "bubbles.placed[0].center: [0.0, 0.0, 0.0] lies inside an obstacle (world.obstacles): it could never leave"
