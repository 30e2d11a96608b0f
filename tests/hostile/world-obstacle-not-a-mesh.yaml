why: an obstacle file that holds no mesh is one line, not the mesh reader's traceback
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.001}]}
  simulation: {mode: realistic}
  world: {obstacles: [{file: rock.ply}]}
files:
  rock.ply: "not a mesh at all\n"
exit: 2
message: "world.obstacles[0].file: 'rock.ply' cannot be read as a mesh"
