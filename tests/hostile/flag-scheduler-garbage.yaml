why: an address with no port is refused before the simulation writes its files
args: [scene.yaml, --scheduler, "garbage"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "is not a Dask scheduler's address"
