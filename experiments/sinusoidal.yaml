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
    approach_height: 0.06 # the fingertips clear the cube's top while the hand closes in: at 0.04 m they are at its
                          # top, and on the slow sway (0.05-0.1 m/s) the hand came in sideways low enough for a
                          # finger to hit it (3 of 50 trials; 0 of 325 at 0.06 m, 0.05-0.5 m/s, seeds 0, 4242, 777)
