# Paper 3.1 (Fig. 5): two bubbles side by side merge, then relax into a circle.
# r1 = r2 = 0.6 at (-0.5, -1.8) and (0.5, -1.8); H = 40 risen in f = 10 steps (v_y = H/f = 4),
# no horizontal motion. 2D: each bubble's area is held, the merged one by (3).
# bubble-render scenes/paper/3.1-two-horizontal.yaml --stage keyframes
version: 1
seed: 0
frames: {count: 11, fps: 10}
bubbles:
  placed:
    - {center: [-0.5, -1.8], radius: 0.6}
    - {center: [0.5, -1.8], radius: 0.6}
simulation:
  dimension: 2
  contour_points: 90
  eta: 0.1
  rise: constant
  rise_speed: 4.0
  swing_sigma: 0.0
  surface: 60.0
  bottom: -10.0
output: {directory: renders/paper-3.1}
