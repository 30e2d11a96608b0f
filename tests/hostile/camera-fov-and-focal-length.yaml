why: a field of view and a focal length say the same thing twice, and may disagree
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {camera: {fov: 40, focal_length: 35}}
exit: 2
message: "give fov or focal_length, not both"
