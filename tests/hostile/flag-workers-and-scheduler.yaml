why: a run uses one engine, a new cluster or a running one, never both
args: [scene.yaml, --workers, "2", --scheduler, "tcp://127.0.0.1:8786"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "not allowed with argument --workers"
