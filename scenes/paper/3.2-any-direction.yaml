# Paper 3.2 (Fig. 6): two bubbles of different sizes meet along a slanted line.
# r1 = 0.5163 at (-0.62034, -1.56054), r2 = 0.64798 at (0.2911, -1.9122); H = 40, f = 10.
version: 1
seed: 0
frames: {count: 11, fps: 10}
bubbles:
  placed:
    - {center: [-0.62034, -1.56054], radius: 0.5163}
    - {center: [0.2911, -1.9122], radius: 0.64798}
simulation:
  dimension: 2
  contour_points: 90
  eta: 0.1
  rise: constant
  rise_speed: 4.0
  swing_sigma: 0.0
  surface: 60.0
  bottom: -10.0
output: {directory: renders/paper-3.2}
