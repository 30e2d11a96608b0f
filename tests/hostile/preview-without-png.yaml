why: a scene that writes no PNG has nothing to preview (it gave an IndexError)
args: [scene.yaml, --stage, preview]
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  output: {directory: out, formats: [exr]}
exit: 2
message: "output.formats: --stage preview shows the PNG frames"
