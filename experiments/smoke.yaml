# A tiny, fast spec for tests: a short linear run at 0.2 m/s with 3 trials.
name: smoke
seed: 7
path:
  type: linear
  speed: 0.2
  start_y: 0.3
observer:
  noise_std: 0.001
predictor:
  degree: 1
  omega: 0
planner:
  horizon: 6
evaluate:
  trials: 3
