why: an empty scheduler address (an unset shell variable) would render locally without a word
args: [scene.yaml, --scheduler, ""]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "--scheduler: is empty"
