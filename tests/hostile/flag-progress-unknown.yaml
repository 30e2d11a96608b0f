why: a farm's progress syntax is one of those bubble-render knows, or the flag is refused
args: [scene.yaml, --progress, deadline]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "invalid choice: 'deadline'"
