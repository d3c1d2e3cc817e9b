# A belt whose speed changes: the linear belt of linear.yaml (x = 0.6 m, the object seen from 0.7 m upstream),
# stepping from 0.1 to 0.3 m/s at a time drawn per trial, uniformly in [0.3, 1.5] s. The studies of
# dgrasp/reproduce.py vary the profile (the 0.3 -> 0.1 step, Akinola et al.'s segments, the random profile) and the
# predictor's memory: predictor.lam, predictor.memory_s and the change detector (predictor.detector).
name: profiles
seed: 0
robot: panda
path:
  type: linear
  speed: 0.1
  x: 0.6
  start_distance: 0.7
  direction: -1
  profile:
    type: step
    at: [0.3, 1.5]
    to: 0.3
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
