why: daylight from a sun at or below the horizon reaches no bubble through Snell's window
scene: |
  version: 1
  bubbles: {placed: [{center: [0, 0], radius: 0.002}]}
  simulation: {mode: realistic}
  render:
    environment: {sun_elevation: -5}
exit: 2
message: "render.environment.sun_elevation: Input should be greater than 0"
