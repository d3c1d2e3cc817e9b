# Akinola et al.'s "vary speed" conveyor on dgrasp's linear belt (x = 0.6 m, the object seen from 0.7 m upstream):
# 10 segments of 0.1 m along the first metre, their speeds falling linearly from 1.0x to 0.6x of path.speed.
name: segments
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_distance: 0.7
  direction: -1
  profile:
    type: segments
    count: 10
    end_factor: 0.6
    length: 1.0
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
