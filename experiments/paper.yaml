# The paper's phase-1 geometry, like for like: belt along -y from y = 0.4 at x = 0.6, 0.1 m/s, pre-grasp 0.5 m
# above (0.6, 0), the hybrid model with degree 1 on both axes and no trigonometric terms, observed at 30 Hz.
name: paper
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_y: 0.4
  direction: -1
arm:
  hover: 0.5
observer:
  type: ground_truth
  rate_hz: 30
  noise_std: 0.002
predictor:
  degree: 1
  omega: 0
evaluate:
  trials: 25
controller:
  type: intercept
  track:               # used by controller.type: track
    approach_height: 0.04
    local_degree: 1
