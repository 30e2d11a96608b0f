# Clear, sunlit shallow water: a diver's exhale in a pool, 1.5 m down. A regulator releases a
# burst of 3 to 8 mm bubbles and a trickle after it (log-normal sizes), which rise, wobble and
# merge in front of the pool's tiled far wall, filmed at 24 fps from 20 cm with a 180-degree
# shutter. Daylight through 1.5 m of water as clear as Jerlov's oceanic type IB lights them: the
# sky and a high sun through Snell's window mirrored in their tops and rims, the plate's blue for
# the light the water scatters. bubble-render scenes/sunlit-pool.yaml
# Plate: scenes/plates/sunlit-pool.jpg (8-bit, display-referred: read through the inverse of
# the PNG's display transform), made by docs/make_pool_plate.py, exposed as a camera's meter
# exposes it (mean luminance 12 % as its sRGB values decode).
version: 1
seed: 24
frames:
  count: 48
  fps: 24
bubbles:
  sources:
    - name: regulator
      shape: disc
      center: [0.01, -0.085]
      size: [0.012, 0.012]
      burst: 30
      rate: 30
      stop: 40
      radius: {distribution: lognormal, mean: 0.0025, spread: 0.35}
simulation:
  mode: realistic
  water: clean
  contact_time: auto
  surface: 0.2
  bottom: -0.2
mesh:
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 64
  background: plates/sunlit-pool.jpg
  camera:
    fov: 40
    position: [0, 0, 0.2]
    target: [0, 0, 0]
    aperture: 0.0015
    focus_distance: 0.2
  motion_blur: {shutter: 0.5, steps: 8}
  environment: {sun_elevation: 65, sun_azimuth: 20}
  water: {absorption: true, depth: 1.5, type: IB}
output:
  directory: renders/sunlit-pool
  name: bubbles.####
  formats: [exr, png]
