name: sinusoidal
seed: 0
robot: panda
sim:
  rate_hz: 240.0
  max_sim_s: 40.0
scene:
  table_x:
  - -0.3
  - 1.0
  table_y:
  - -0.8
  - 0.8
  belt_height: 0.04
  belt_width: 0.2
arm:
  pregrasp:
  - 0.6
  - 0.0
  hover: 0.25
  lift_height: 0.15
  ik_tol: 0.0001
  velocity_scale: 1.0
  acceleration_scale: 1.0
  torso_height: 0.0
object:
  shape: cube
  size: 0.05
  mass: 0.1
  friction: 0.8
path:
  speed: 0.1
  ramp: 0.3
  type: sinusoidal
  x: 0.6
  start_y: null
  start_distance: 0.6
  direction: -1
  amplitude: 0.08
  frequency: 0.25
observer:
  type: camera
  rate_hz: 30.0
  noise_std: 0.0
  camera: side
  eye: null
  target: null
  fov: 60.0
  width: 320
  height: 240
  frame_s: 0.03
predictor:
  degree:
  - 0
  - 1
  omega: path
  oscillation: x
  lam: 1.0
  delta: 100000000.0
  converge_tol: 0.005
  min_observations: 10
  horizon: 1.5
  converge_std: 0.003
planner:
  horizon: 30.0
  dt: 0.01
  k: 8
  spacing: 0.02
  ik_timeout: 0.05
  ik_solver: pybullet
  ik_solvers: 4
  tpose_table: auto
  compute_time: model
  ik_call_s: 0.002
  plan_call_s: 0.005
  margin: 0.05
  refine_arrival: true
gripper:
  max_opening: 0.08
  velocity: 0.1
  force: 30.0
evaluate:
  trials: 25
  start_jitter: 0.02
