why: a file cut short is bad input (exit 2), and the error says where its JSON stops
args: [scene.yaml, --stage, render, --frames, "1"]
scene: |
  version: 1
  frames: {count: 1}
  simulation: {contour_points: 8}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {variant: scalar_rgb}
files:
  renders/sim/frame.0001.json: |
      {"format":"bubble-render-simulation","version":4,"frame":1,"step":0,"time":0.0,"mode":"paper","dimension":3,"contour_points":8,"simulation_hash":"","bubbles":[{"id":0,"parents":[],"center":[-1.7659932334540924e-17,-1.1773288223027284e-17],"control_points":[[0.5271001102523706,0.0],[0.3727160623236281,0.3
exit: 2
message: "renders/sim/frame.0001.json:2:1: is not JSON"
