why: a folder given as the scheduler file is refused before anything is written
args: [scene.yaml, --scheduler, "."]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "is not a Dask scheduler file"
