# The default scene's simulation (same seed and bubbles, so the same motion) over a second plate,
# a murky lake, with other lighting: a dimmer environment turned away, a soft sun disc above
# and a touch of roughness. bubble-render scenes/swap-murky-lake.yaml
# Plate: scenes/plates/murky-lake.jpg (8-bit, read as sRGB); see scenes/plates/README.md.
version: 1
seed: 7
frames:
  count: 48
  fps: 24
bubbles:
  placed:
    - {center: [-3.3, -2.2], radius: 0.42}
    - {center: [-2.42, -2.05], radius: 0.38}
    - {center: [-0.9, -3.1], radius: 0.55}
    - {center: [0.25, -2.75], radius: 0.5}
    - {center: [0.95, -1.7], radius: 0.3}
    - {center: [2.3, -2.6], radius: 0.62}
    - {center: [3.5, -1.5], radius: 0.35}
simulation:
  contour_points: 90
  steps_per_frame: 1
  eta: 0.05
  rise_speed: 0.1
  swing_sigma: 0.8
mesh:
  profile_points: 45
  segments: 36
render:
  resolution: [640, 360]
  spp: 64
  max_depth: 17
  sampler: multijitter
  background: plates/murky-lake.jpg
  background_distance: 6.0
  camera:
    fov: 40
    position: [0, 0.5, 14]
    target: [0, 0.5, 0]
  environment: {image: "builtin:underwater", rotation: 120, intensity: 0.5}
  lights:
    - {type: disc, position: [-4, 9, 3], target: [0, 0, 0], size: 2.0, color: [1.0, 0.95, 0.8], intensity: 6}
  exposure: -0.5
  roughness: 0.02
output:
  directory: renders/swap-murky-lake
  name: bubbles.####
  formats: [exr, png]
