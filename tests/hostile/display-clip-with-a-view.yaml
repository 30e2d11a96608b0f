why: the plain sRGB curve has no OpenColorIO view to go with it
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  output: {display: clip, view: ACES 2.0 - SDR 100 nits (Rec.709)}
exit: 2
message: "output: display 'clip' is the plain sRGB curve: leave view out"
