why: a truncated PNG frame gave libpng's own lines and a traceback, some after the movie was written
args: [scene.yaml, --stage, preview, --frames, "1"]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18]}
  output: {directory: out}
files:
  out/bubbles.0001.png: {image: [32, 18], value: 0.5, truncate: 70}
exit: 2
message: "frame 1's PNG: image"
