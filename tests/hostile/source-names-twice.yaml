why: two sources of one name would share a random stream, so the second is refused
args: [scene.yaml]
scene: |
  version: 1
  bubbles:
    sources:
      - {name: leak, center: [0, -2], rate: 1, radius: {distribution: uniform, range: [0.1, 0.2]}}
      - {name: leak, center: [1, -2], rate: 1, radius: {distribution: uniform, range: [0.1, 0.2]}}
exit: 2
message: "each source needs a name of its own"
