# A tracked shot: a handheld camera 15 cm from an air stone's column of 2 mm bubbles dollies
# 6 cm to the right over a second, panning to keep the column in view, in front of a reef wall
# 0.6 m behind it, 1.2 m down in water of Jerlov's coastal type 9C. The plates
# (scenes/plates/tracked-reef/reef.1001-1024.jpg, numbered from the shot's frame 1001) were
# filmed by that camera, and scenes/tracks/tracked-reef.chan (Nuke's .chan) and .usda (USD) are
# its matchmove; both come from docs/make_tracked_shot.py, so the track fits the plates exactly.
# The bubbles live in the world: they show the parallax of the moving camera, and its motion
# blurs them as it blurs the plate. bubble-render scenes/tracked-reef.yaml
version: 1
seed: 11
frames:
  count: 24
  fps: 24
  shot_start: 1001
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
  background: plates/tracked-reef/reef.####.jpg
  background_distance: 0.6
  camera:
    track: tracks/tracked-reef.chan
    focus_distance: 0.15
  motion_blur: {shutter: 0.5, steps: 8}
  water: {absorption: true, depth: 1.2, type: 9C}
output:
  directory: renders/tracked-reef
  name: bubbles.####
  formats: [exr, png]
