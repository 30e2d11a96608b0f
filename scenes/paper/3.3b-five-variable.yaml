# Paper 3.3, second experiment (Fig. 7b): 5 bubbles whose rise speed follows (14), faster
# towards the surface (zeta = 1, H = surface - bottom = 43); 5 become 3, the second merge
# late in the rise as one bubble gains on another.
version: 1
seed: 40
frames: {count: 41, fps: 10}
bubbles:
  random: {count: 5, radius: [0.3, 0.7], region: [[-3, -3], [3, -1]]}
simulation:
  dimension: 2
  contour_points: 90
  eta: 0.05
  rise: variable
  rise_speed: 0.5
  zeta: 1.0
  swing: bounded
  swing_sigma: 0.8
  surface: 40.0
  bottom: -3.0
output: {directory: renders/paper-3.3b}
