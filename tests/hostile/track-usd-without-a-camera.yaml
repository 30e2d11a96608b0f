why: a USD stage with no camera in it has no track to give
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.usda}}
files:
  shot.usda: |
    #usda 1.0
    def Xform "set"
    {
    }
exit: 2
message: "must hold one UsdGeom.Camera, it holds 0 (none)"
