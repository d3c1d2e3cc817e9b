# A tiny, fast spec for tests: a short linear run at 0.2 m/s with 3 trials.
name: smoke
seed: 7
path:
  type: linear
  speed: 0.2
  start_distance: 0.5
arm:
  hover: 0.25
observer:
  rate_hz: 60
  noise_std: 0.001
predictor:
  degree: [0, 1]
  omega: 0
  converge_tol: 0.005
planner:
  horizon: 6
evaluate:
  trials: 3
