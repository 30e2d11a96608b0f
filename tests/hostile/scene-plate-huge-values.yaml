why: a plate of finite 3e38 passed the image checks and overflowed after the simulation files were written
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {background: plate.exr}
files:
  plate.exr: {image: [8, 8], value: 3.0e38}
exit: 2
message: "has values up to 3e+38"
