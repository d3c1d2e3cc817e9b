# A cube on a carrier that moves along -y at 0.1 m/s while swaying in x: A = 0.08 m at 0.25 Hz.
name: sinusoidal
seed: 0
robot: panda
path:
  type: sinusoidal
  speed: 0.1
  x: 0.6
  start_y: 0.4
  direction: -1
  amplitude: 0.08
  frequency: 0.25
observer:
  type: ground_truth
  rate_hz: 30
  noise_std: 0.002
predictor:
  degree: 1
  omega: auto
evaluate:
  trials: 25
