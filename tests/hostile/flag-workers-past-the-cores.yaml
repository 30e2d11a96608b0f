why: a typo of a worker count would start a thousand processes, each with its own renderer
args: [scene.yaml, --workers, "1000"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "is more than this machine's"
