# A belt whose speed changes at random: on dgrasp's linear belt (x = 0.6 m, the object seen from 0.7 m upstream),
# from 0.1 m/s the speed jumps at the times of a Poisson process of 1 per second to speeds drawn uniformly in
# [0.05, 0.3] m/s, all drawn per trial from the trial's generator.
name: random_speed
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_distance: 0.7
  direction: -1
  profile:
    type: random
    rate: 1.0
    low: 0.05
    high: 0.3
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
  detector: cusum      # the belt changes speed: the fit restarts when its innovations say so (off: it never forgets,
                       # and the intercept controller's plan made before a step is kept until the object has passed)
evaluate:
  trials: 25
