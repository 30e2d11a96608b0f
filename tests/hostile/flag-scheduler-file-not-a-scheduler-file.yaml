why: a JSON file without an address is no scheduler file (it crashed inside Dask after the simulation)
args: [scene.yaml, --scheduler, "cluster.json"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
files:
  cluster.json: '{"workers": 4}'
exit: 2
message: "is not a Dask scheduler file"
