# The paper's mobile-manipulation scenario: the base drives toward the table at 0.1 m/s from 0.35 m back and brakes to
# rest at its home position at 3.5 s, while the robot observes, plans and grasps a cube resting within ±3 cm of
# (0.6, 0). base.wait: true is the baseline that drives, stops, then grasps. Otherwise the paper's static test.
name: mobile
seed: 0
robot: panda
path:
  type: static
  position: [0.6, 0.0]
  spread: 0.03
base:
  velocity: [0.1, 0.0]
  start: [-0.35, 0.0]
  stop_at: 3.5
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
    approach_height: 0.06 # met 4 cm above the grasp height, the fingertips are 4 mm above the cube's top, and the
                          # approach from the 0.5 m hover comes down to it while still 2 cm behind the object: the
                          # leading finger clipped its top edge (5 of 100 trials, t = 1.31-1.37 s); 0 of 200 at 0.06
    local_degree: 1
