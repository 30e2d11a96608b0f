why: a source above the surface would release bubbles that burst at once, so it is refused with its key
args: [scene.yaml]
scene: |
  version: 1
  bubbles:
    sources:
      - {name: leak, center: [0, 1000], rate: 1, radius: {distribution: uniform, range: [0.1, 0.2]}}
exit: 2
message: "bubbles.sources[0].center: the source must lie inside the water"
