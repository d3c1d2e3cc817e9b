# A cube on a turntable: circle of radius 0.15 m around (0.6, 0), 0.1 m/s along the circle.
name: circular
seed: 0
robot: panda
path:
  type: circular
  speed: 0.1
  center: [0.6, 0.0]
  radius: 0.15
  start_angle: 90
observer:
  type: ground_truth
  rate_hz: 30
  noise_std: 0.002
predictor:
  degree: 0
  omega: auto
evaluate:
  trials: 25
