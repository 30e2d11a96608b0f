# A real shot: a hundred and twenty air bubbles of 1.4 to 5 mm rise at their true speed through a murky lake,
# filmed at 24 fps from 9 cm away. Realistic mode (metres, seconds): released from rest, they
# accelerate to Tomiyama's terminal velocity, the larger ones oblate, wobbling and zigzagging;
# touching pairs merge once the film between them drains. A 180-degree shutter blurs their
# motion, a thin lens focused 1 cm in front of them softens their edges, and daylight lights
# them: the sky and the sun through Snell's window 1.2 m up, through water as murky as
# Jerlov's coastal type 9C, the plate's own colours for the light the lake scatters.
# bubble-render scenes/realistic-lake.yaml
# Plate: scenes/plates/murky-lake.jpg (8-bit, display-referred: read through the inverse of
# the PNG's display transform, so the PNG shows it as it was); see scenes/plates/README.md.
version: 1
seed: 11
frames:
  count: 48
  fps: 24
bubbles:
  random:
    count: 120
    radius: [0.0007, 0.0025]
    region: [[-0.035, -0.45], [0.035, -0.02]]
simulation:
  mode: realistic
  water: contaminated
  contact_time: auto
  surface: 0.05
  bottom: -0.5
mesh:
  # bubbles 10 to 50 px across need a tenth of the default mesh: a frame rebuilds the BVH of
  # every triangle of its sub-frame states, which is most of a frame's time here without it
  level_of_detail: true
render:
  resolution: [640, 360]
  spp: 64
  background: plates/murky-lake.jpg
  camera:
    fov: 40
    position: [0, 0, 0.09]
    target: [0, 0, 0]
    aperture: 0.0012
    focus_distance: 0.08
  motion_blur: {shutter: 0.5, steps: 8}
  water: {absorption: true, depth: 1.2, type: 9C}
output:
  directory: renders/realistic-lake
  name: bubbles.####
  formats: [exr, png]
