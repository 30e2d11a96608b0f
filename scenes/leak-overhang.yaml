# A world the bubbles rise in: a gas leak on the seabed under a rock shelf. Bubbles of 2 to 5 mm
# stream from the leak, rise against the shelf's underside, gather there, slide up its 22-degree
# slope and spill from its upper edge, carried a little to the right by a 1 cm/s current; the
# ones that rise past the shelf are held out where its face stands in front of them. Realistic
# mode (metres, seconds), filmed at 24 fps from 26 cm, 3 m down in Jerlov's coastal type 1C.
# bubble-render scenes/leak-overhang.yaml
# Plate and obstacle: scenes/plates/leak-overhang.jpg and scenes/obstacles/leak-overhang.obj,
# the same shelf, made by docs/make_obstacle_shots.py (the plate ray-cast from this camera).
version: 1
seed: 17
frames:
  count: 96
  fps: 24
bubbles:
  sources:
    - name: leak
      shape: disc
      center: [-0.03, -0.064]
      size: [0.004, 0.004]
      rate: 30
      radius: {distribution: lognormal, mean: 0.0016, spread: 0.3}
simulation:
  mode: realistic
  water: contaminated
  contact_time: auto
  surface: 0.1
  bottom: -0.08
world:
  obstacles: [{file: obstacles/leak-overhang.obj}]
  flow: {uniform: [0.01, 0, 0]}
mesh:
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 64
  background: plates/leak-overhang.jpg
  camera:
    fov: 40
    position: [0, -0.015, 0.26]
    target: [0, 0, 0]
  motion_blur: {shutter: 0.5, steps: 8}
  # the window's light against the plate's exposure, as the other daylight scenes set it
  environment: {sky_brightness: 3}
  water: {absorption: true, depth: 3, type: 1C}
output:
  directory: renders/leak-overhang
  name: bubbles.####
  formats: [exr, png]
