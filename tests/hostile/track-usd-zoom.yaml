why: a lens that zooms during the shot would need a kernel and a plate layout a frame
scene: |
  version: 1
  frames: {count: 3}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], camera: {track: shot.usda, focus_distance: 10}}
files:
  shot.usda: |
    #usda 1.0
    def Camera "shot"
    {
        float focalLength.timeSamples = { 1: 35, 3: 50 }
        float horizontalAperture = 36
        double3 xformOp:translate = (0, 0, 10)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
exit: 2
message: "render.camera.track: the lens changes over the frames"
