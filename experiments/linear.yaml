# A 5 cm cube on a conveyor belt along x = 0.6 m, at the paper's 0.1 m/s, grasped by the Panda.
# dgrasp's setup: the object is seen from 0.7 m upstream (start_y null: flips with path.direction), the arm waits
# 0.25 m above the belt, and the belt's known axis is used by fitting x as a constant (degree [0, 1]).
# experiments/paper.yaml keeps the paper's own geometry (start 0.4 m, pre-grasp 0.5 m high) for a like-for-like run.
name: linear
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_distance: 0.7
  direction: -1
arm:
  hover: 0.25
observer:
  type: ground_truth
  rate_hz: 60
  noise_std: 0.002
predictor:
  degree: [0, 1]
  omega: 0
  converge_tol: 0.005
evaluate:
  trials: 25
controller:
  type: intercept
  track:               # used by controller.type: track
    approach_height: 0.04
    local_degree: 1    # the belt is straight: a local line; it converges in 0.15 s
    descend_speed: 0.2 # a gentler descent: at 0.7 m/s a 0.4 m/s descent saturates the joints and the hand lags
    meet_slack: 0.15   # the belt's prediction barely moves: meet earlier, while the object is still well in reach
