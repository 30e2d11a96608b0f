# A world the bubbles rise in: a diver's exhale under the lower edge of the mask, in a current.
# The regulator below the mask releases a burst of 3 to 8 mm bubbles and a trickle after it;
# they rise against the mask's edge, run along under it and spill past its end, carried to the
# right by a 5 cm/s current; the ones behind the mask are held out where it stands in front of
# them. Realistic mode (metres, seconds), filmed at 24 fps from 22 cm beside the diver, 3 m
# down in Jerlov's coastal type 1C. bubble-render scenes/diver-mask.yaml
# Plate and obstacle: scenes/plates/diver-mask.jpg and scenes/obstacles/diver-mask.obj, the same
# mask edge, made by docs/make_obstacle_shots.py (the plate ray-cast from this camera).
version: 1
seed: 23
frames:
  count: 72
  fps: 24
bubbles:
  sources:
    - name: regulator
      shape: disc
      center: [-0.045, -0.04]
      size: [0.008, 0.008]
      burst: 20
      rate: 25
      stop: 60
      radius: {distribution: lognormal, mean: 0.0022, spread: 0.35}
simulation:
  mode: realistic
  water: clean
  contact_time: auto
  surface: 0.2
  bottom: -0.2
world:
  obstacles: [{file: obstacles/diver-mask.obj}]
  flow: {uniform: [0.05, 0, 0]}
mesh:
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 64
  background: plates/diver-mask.jpg
  camera:
    fov: 45
    position: [0, 0, 0.22]
    target: [0, 0, 0]
  motion_blur: {shutter: 0.5, steps: 8}
  # the window's light against the plate's exposure, as the other daylight scenes set it
  environment: {sky_brightness: 3}
  water: {absorption: true, depth: 3, type: 1C}
output:
  directory: renders/diver-mask
  name: bubbles.####
  formats: [exr, png]
