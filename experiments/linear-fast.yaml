# The belt at 0.7 and 1.0 m/s: a line-tracking cell for grasping on the move (docs/track.md, "1.0 m/s on the belt").
# A 5 cm cube on a belt along x = 0.7 m, running along -y; it is seen 0.6 m upstream (a 0.7 m run-up and its ramp
# would start off the table at these speeds). What the cell changes from linear.yaml, and why (each measured):
# - the belt at x = 0.7 m: at x = 0.6 m no stretch of it lets the Panda follow 1 m/s within 0.85 of its joint
#   velocity limits with the hand's yaw held; at x = 0.7 m y in [-0.25, 0.25] m does;
# - the arm waits 0.3 m upstream (arm.pregrasp), 0.15 m above the table: it meets the object after 0.2-0.3 s of
#   run-up, not 0.5 s from the belt's middle, so the grasp is done before the object leaves that stretch;
# - the hand opened to 7 cm for the 5 cm cube (gripper.max_opening) and closing from the meeting on
#   (controller.track.close_above = approach_height): the close takes 0.2 s, not 0.3 s, and overlaps the descent.
# For path.direction 1 the arm waits on the other side: make reproduce pairs the two
# (--grid "path.direction,arm.pregrasp=-1,[0.7,0.3];1,[0.7,-0.3]").
name: linear-fast
seed: 0
robot: panda
path:
  type: linear
  speed: 1.0
  x: 0.7
  start_distance: 0.6
  direction: -1
arm:
  pregrasp: [0.7, 0.3]
  hover: 0.15
gripper:
  max_opening: 0.07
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
  type: track
  track:
    approach_height: 0.04
    close_above: 0.04  # close from the meeting on: the fingers reach the cube as the hand reaches the grasp height
    local_degree: 1    # the belt is straight: a local line; it converges in 0.15 s
    descend_speed: 0.2 # a gentler descent: at 0.7 m/s a 0.4 m/s descent saturates the joints and the hand lags
    meet_slack: 0.15   # the belt's prediction barely moves: meet earlier, while the object is still well in reach
