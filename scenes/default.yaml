# The default scene: seven air bubbles rise through sunlit water, swing, and merge in pairs and
# threes, over the built-in underwater plate. `bubble-render scenes/default.yaml`.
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
  spp: 128
  noise: 0.03
  max_depth: 17
  variant: auto
  sampler: multijitter
  background: builtin:underwater
  background_distance: 6.0
  camera:
    fov: 40
    position: [0, 0.5, 14]
    target: [0, 0.5, 0]
output:
  directory: renders/default
  name: bubbles.####
  formats: [exr, png]
  meshes: true
