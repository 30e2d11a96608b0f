why: a port past 65535 is refused before the simulation writes its files
args: [scene.yaml, --scheduler, "tcp://127.0.0.1:99999"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "is not a Dask scheduler's address"
