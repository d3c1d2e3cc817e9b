# The t_pose sweep of the paper's Fig. 4-6: pre-grasp 0.5 m above (0.6, 0); y from 0.4 to -0.4 in 81 points.
name: tpose
seed: 0
robot: panda
arm:
  pregrasp: [0.6, 0.0]
  hover: 0.5
