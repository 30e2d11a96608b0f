# An air stone in a tank: a steady column of 2 mm bubbles rises from a 12 mm disc on the
# bottom, forty a second, at their true speed (realistic mode: metres, seconds), wobbling and
# zigzagging as they accelerate; they burst at the surface above the frame. Sizes are
# log-normal, as an air stone's are. Daylight from 1.2 m above, through water as murky as
# Jerlov's coastal type 9C, lights them. bubble-render scenes/stream-airstone.yaml
# Plate: scenes/plates/murky-lake.jpg (8-bit, display-referred: read through the inverse of
# the PNG's display transform, so the PNG shows it as it was); see scenes/plates/README.md.
version: 1
seed: 5
frames:
  count: 96
  fps: 24
bubbles:
  sources:
    - name: airstone
      shape: disc
      center: [0.0, -0.075]
      size: [0.006, 0.006]
      rate: 40
      radius: {distribution: lognormal, mean: 0.0012, spread: 0.25}
simulation:
  mode: realistic
  water: contaminated
  contact_time: auto
  surface: 0.08
  bottom: -0.08
mesh:
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 64
  background: plates/murky-lake.jpg
  camera:
    fov: 40
    position: [0, 0, 0.22]
    target: [0, 0, 0]
  motion_blur: {shutter: 0.5, steps: 8}
  water: {absorption: true, depth: 1.2, type: 9C}
output:
  directory: renders/stream-airstone
  name: bubbles.####
  formats: [exr, png]
