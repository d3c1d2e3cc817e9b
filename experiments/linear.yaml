# The paper's phase-1 setup: a 5 cm cube on a belt along -y from y = 0.4 at x = 0.6, 0.1 m/s, Panda arm.
name: linear
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_y: 0.4
  direction: -1
observer:
  type: ground_truth
  rate_hz: 30
  noise_std: 0.002
predictor:
  degree: 1
  omega: 0
evaluate:
  trials: 25
