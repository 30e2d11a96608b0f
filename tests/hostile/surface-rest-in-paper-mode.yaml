why: paper mode's bubbles burst at the surface, and a rest there is in seconds where the paper counts steps
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  simulation: {surface_lifetime: 2}
exit: 2
message: "simulation.surface_lifetime: a rest at the surface is in seconds: it needs simulation.mode: realistic"
