why: a bubble without its volume gave a bare KeyError
args: [scene.yaml, --stage, render, --frames, "1"]
scene: |
  version: 1
  frames: {count: 1}
  simulation: {contour_points: 8}
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  render: {variant: scalar_rgb}
files:
  renders/sim/frame.0001.json: |
      {"format":"bubble-render-simulation","version":4,"frame":1,"step":0,"time":0.0,"mode":"paper","dimension":3,"contour_points":8,"simulation_hash":"","bubbles":[{"id":0,"parents":[],"center":[-1.7659932334540924e-17,-1.1773288223027284e-17],"control_points":[[0.5271001102523706,0.0],[0.3727160623236281,0.37271606232362803],[3.227557314253913e-17,0.5271001102523706],[-0.37271606232362803,0.3727160623236281],[-0.5271001102523706,6.455114628507826e-17],[-0.37271606232362814,-0.37271606232362803],[-9.682671942761738e-17,-0.5271001102523706],[0.372716062323628,-0.37271606232362814]],"area":0.7858347101744552,"axis":[0.0,1.0],"depth":0.0,"born":0,"backward":[0.012573022109339313,0.09999999999999999,0.0],"forward":[0.012573022109339313,0.09999999999999999,0.0]}]}
exit: 2
message: "renders/sim/frame.0001.json: bubbles[0].volume: missing"
