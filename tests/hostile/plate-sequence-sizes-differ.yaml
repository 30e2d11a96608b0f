why: a plate sequence whose frames differ in size is two plates spliced together
scene: |
  version: 1
  frames: {count: 2}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {resolution: [32, 18], background: plates/shot.%04d.png}
files:
  plates/shot.0001.png: {image: [32, 18]}
  plates/shot.0002.png: {image: [64, 36]}
exit: 2
message: "is 64x36 pixels, frame 1's 32x18: a plate sequence is of one size"
