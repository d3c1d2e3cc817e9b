# Akinola et al. (IROS 2021)'s conveyor protocol: a straight belt at a random pose per trial, its centre line
# 0.3-0.7 m from the robot base with its nearest point at a polar angle drawn in [-90, 90] degrees, the object
# starting 0.5 m upstream of that point (the middle of their 1.0 m path), at 5 cm/s; their "vary speed" conveyor is
# path.profile.type=segments (10 segments falling from 1.0x to 0.6x of nominal over the 1.0 m). Unlike theirs, the
# belt does not stop at the end of the metre: an object not caught keeps going. Both axes move, so x and y are
# fitted as lines; the planner's t_pose table covers the whole table at every grasp yaw (planner.tpose_grid auto).
name: akinola
seed: 0
robot: panda
scene:
  table_x: [-0.7, 1.3]
  table_y: [-1.0, 1.0]
path:
  type: linear
  speed: 0.05
  start_distance: 0.5
  direction: -1
  pose:
    distance: [0.3, 0.7]
    angle: [-90, 90]
arm:
  hover: 0.25
observer:
  type: ground_truth
  rate_hz: 60
  noise_std: 0.002
predictor:
  degree: 1
  omega: 0
  converge_tol: 0.005
planner:
  horizon: 30
evaluate:
  trials: 25
