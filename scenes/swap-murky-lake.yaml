# The default scene's simulation (same seed and bubbles, so the same motion) over a second plate,
# a murky lake, with other lighting: a dimmer environment turned away, a soft sun disc above
# and a touch of roughness. bubble-render scenes/swap-murky-lake.yaml
# Plate: scenes/plates/murky-lake.jpg (8-bit, read as sRGB); see scenes/plates/README.md.
extends: default.yaml
render:
  spp: 64
  background: plates/murky-lake.jpg
  environment: {image: "builtin:underwater", rotation: 120, intensity: 0.5}
  lights:
    - {type: disc, position: [-4, 9, 3], target: [0, 0, 0], size: 2.0, color: [1.0, 0.95, 0.8], intensity: 6}
  exposure: -0.5
  roughness: 0.02
output: {directory: renders/swap-murky-lake}
