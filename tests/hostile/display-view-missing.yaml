why: a display transform the OpenColorIO config lacks cannot encode the PNG
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  output:
    display: sRGB - Display
    view: Filmic
exit: 2
message: "output.view: 'Filmic' is not a view of 'sRGB - Display', must be one of"
