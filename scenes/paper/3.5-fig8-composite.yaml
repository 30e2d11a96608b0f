# Paper 3.4 / 3.5 (Fig. 8): 5 bubbles, radii in [0.40, 0.80], 90 contour points, revolved into
# 3D (1622 vertices and 3240 faces each) and composited into an underwater image; merged bubbles
# grow round. The data of the paper's performance figures (benchmarks/simulator.py).
version: 1
seed: 15
frames: {count: 48, fps: 24}
bubbles:
  random: {count: 5, radius: [0.4, 0.8], region: [[-4, -3], [4, -1]]}
simulation:
  dimension: 3
  contour_points: 90
  eta: 0.05
  rise_speed: 0.1
  swing: bounded
  swing_sigma: 0.8
mesh: {profile_points: 45, segments: 36}
render:
  camera: {fov: 40, position: [0, 0, 14], target: [0, 0, 0]}
output: {directory: renders/paper-3.5}
