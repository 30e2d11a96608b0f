# A crowd: ten thousand air bubbles rise through open water, touching ones merge, and the
# merged ones relax to round again; the camera looks into the middle of the cloud. Bubbles that
# never merged share one sphere mesh, scaled to each, and every mesh is made to its size on
# screen, so a frame of 10 000 bubbles costs about what 2 000 full meshes would.
# bubble-render scenes/crowd-10k.yaml
version: 1
seed: 21
frames:
  count: 48
  fps: 24
bubbles:
  random:
    count: 10000
    radius: [0.05, 0.14]
    region: [[-25, -25], [25, 25]]
simulation:
  contour_points: 48
  bottom: -30
  surface: 40
mesh:
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 32
  camera:
    fov: 40
    position: [0, 0, 14]
    target: [0, 0, 0]
output:
  directory: renders/crowd-10k
  name: bubbles.####
  formats: [exr, png]
