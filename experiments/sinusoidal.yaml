# A cube on a steering carrier plate: along -y at 0.1 m/s while swaying in x, A = 0.08 m at 0.25 Hz.
# x is fitted as a constant plus one cos/sin pair, y as a line; the robot is not told the sway's frequency: it
# estimates ω from the observations (omega: auto).
name: sinusoidal
seed: 0
robot: panda
path:
  type: sinusoidal
  speed: 0.1
  x: 0.6
  start_distance: 0.6
  ramp: 0.3
  direction: -1
  amplitude: 0.08
  frequency: 0.25
arm:
  hover: 0.25
observer:
  type: ground_truth
  rate_hz: 60
  noise_std: 0.002
predictor:
  degree: [0, 1]
  omega: auto
  oscillation: x
  converge_tol: 0.005
evaluate:
  trials: 25
controller:
  type: intercept
  track:               # used by controller.type: track (a local quadratic fit: it needs no frequency)
    approach_height: 0.04
