why: the paper's bubbles share one plane, and its coalescence judges them there
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0, 3], radius: 0.5}]}
exit: 2
message: "bubbles.placed[0].center: a centre in depth is the third dimension's: it needs simulation.mode: realistic"
