# The default scene's simulation over a third look: a dusk reef plate (a float EXR, taken as
# linear), lit by a torch-light environment map instead of the sky, through absorbing water.
# bubble-render scenes/swap-dusk-reef.yaml
# Plate and environment: scenes/plates/dusk-reef.exr, scenes/environments/torch.exr.
extends: default.yaml
render:
  spp: 64
  background: plates/dusk-reef.exr
  environment: {image: environments/torch.exr, rotation: 0, intensity: 1.0}
  exposure: 0.5
  water: {absorption: true, metres_per_unit: 0.1}
output: {directory: renders/swap-dusk-reef}
