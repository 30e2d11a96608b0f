why: no workers is no cluster, so the flag is refused before anything is simulated or started
args: [scene.yaml, --workers, "0"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "is not a positive whole number"
