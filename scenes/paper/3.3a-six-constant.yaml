# Paper 3.3, first experiment (Fig. 7a): 6 bubbles at constant speed, swinging by (13) with
# sigma = 0.8; radii U[0.30, 0.70], centres uniform in [-3, 3] x [-3, -1]. 6 become 5 (seed 31
# merges a pair after 16 steps).
version: 1
seed: 31
frames: {count: 41, fps: 10}
bubbles:
  random: {count: 6, radius: [0.3, 0.7], region: [[-3, -3], [3, -1]]}
simulation:
  dimension: 2
  contour_points: 90
  eta: 0.05
  rise: constant
  rise_speed: 1.0
  swing: bounded
  swing_sigma: 0.8
  surface: 40.0
  bottom: -3.0
output: {directory: renders/paper-3.3a}
