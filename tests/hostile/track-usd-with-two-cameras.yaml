why: a USD stage with two cameras does not say which one the shot was filmed with
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.usda}}
files:
  shot.usda: |
    #usda 1.0
    def Camera "main"
    {
    }
    def Camera "witness"
    {
    }
exit: 2
message: "it holds 2 (/main, /witness)"
