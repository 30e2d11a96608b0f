why: the USD stage holds every frame, so one process writes it (refused before a cluster starts)
args: [scene.yaml, --workers, "2", --set, "output.usd=true"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "output.usd writes one stage of every frame from one process"
