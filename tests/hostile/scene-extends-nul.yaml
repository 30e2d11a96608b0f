why: a NUL byte in the name of the scene file extended escaped as a ValueError traceback
scene: |
  version: 1
  extends: "base\0.yaml"
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
exit: 2
message: "extends: a path cannot hold a NUL character"
