why: a switch is true or false; "yes" and 1 were taken for true where numbers refuse booleans
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.5}]}
  mesh: {level_of_detail: "yes"}
exit: 2
message: "mesh.level_of_detail: Input should be a valid boolean"
