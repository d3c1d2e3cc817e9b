# The paper's static grasp test (its results80.csv: 79/80) at its phase-1 geometry: a cube at rest on a pad within
# ±5 cm of (0.6, 0), pre-grasp 0.5 m above, the hybrid model with degree 1 and no trigonometric terms, 30 Hz.
name: static
seed: 0
robot: panda
path:
  type: static
  position: [0.6, 0.0]
  spread: 0.05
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
  trials: 80
controller:
  type: intercept
  track:               # used by controller.type: track
    approach_height: 0.04
    local_degree: 1
