why: an obstacle file that is a device would be read for ever, here and in the simulation's key
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {obstacles: [{file: rock.obj}]}
files:
  rock.obj: {symlink: /dev/zero}
exit: 2
message: "world.obstacles[0].file: 'rock.obj' is not a regular file"
