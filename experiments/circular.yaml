# A cube on a turntable: a circle of radius 0.15 m around (0.6, 0) at 0.1 m/s, counter-clockwise from 90°.
# The circle model shares one rotating cos/sin pair between x and y; the robot is not told ω: it estimates it from
# the observations (omega: auto) and the fit learns centre, radius, phase and direction. omega: path (ω given) is
# the ablation in results/ablations/omega.
name: circular
seed: 0
robot: panda
path:
  type: circular
  speed: 0.1
  center: [0.6, 0.0]
  radius: 0.15
  start_angle: 90
arm:
  hover: 0.25
observer:
  type: ground_truth
  rate_hz: 60
  noise_std: 0.002
predictor:
  degree: 0
  omega: auto
  oscillation: circle
  converge_tol: 0.005
evaluate:
  trials: 25
controller:
  type: intercept
  track:               # used by controller.type: track
    approach_height: 0.06
    descend_speed: 0.3 # descending at 0.4 m/s while the wrist turns with the cube (1.3 rad/s at 0.2 m/s) took joints
                       # 5 and 7 past what the velocity layer gives: the hand drifted 13 mm and a finger hit the
                       # cube (3 of 75 trials at 0.2 m/s, seeds 0, 4242, 777); at 0.3 m/s 350/350 over 0.05-0.5 m/s
    predictor: path    # the circle model (omega estimated): a local polynomial cannot extrapolate a 0.15 m circle
