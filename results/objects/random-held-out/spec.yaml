name: linear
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
  shape: random_urdf
  size: 0.05
  dims: null
  radius: null
  height: null
  urdf: null
  index: 12
  scale: 0.6
  mass: 0.1
  friction: 0.8
path:
  speed: 0.2
  ramp: 0.25
  profile:
    type: constant
  type: linear
  x: 0.6
  start_y: null
  start_distance: 0.7
  direction: -1
  angle: null
  pose: null
observer:
  type: ground_truth
  rate_hz: 60.0
  noise_std: 0.002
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
  omega: 0.0
  oscillation: both
  lam: null
  memory_s: null
  detector: 'off'
  detect_threshold: 35.0
  detect_drift: 2.0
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
  tpose_table: auto
  tpose_grid: auto
  tpose_step: 0.1
  compute_time: model
  ik_call_s: 0.0005
  plan_call_s: 0.005
  jacobian_call_s: 0.0002
  otg_call_s: 0.0002
  margin: 0.05
  max_replans: 3
  provisional: true
  refine_arrival: true
controller:
  type: intercept
  track:
    rate_hz: 60.0
    gain: 10.0
    approach_height: 0.04
    descend_speed: 0.2
    close_above: 0.02
    lift_speed: 0.5
    brake: 3.0
    meet_step: 0.05
    meet_horizon: null
    replan_tol: 0.005
    meet_slack: 0.15
    on_tol: 0.004
    close_tol: 0.005
    yaw_tol: 8.0
    predictor: local
    local_degree: 1
    local_memory_s: 0.4
    converge_std: 0.01
    converge_horizon: 0.3
gripper:
  max_opening: 0.08
  velocity: 0.1
  force: 30.0
evaluate:
  trials: 25
  start_jitter: 0.02
base:
  velocity:
  - 0.0
  - 0.0
  start:
  - 0.0
  - 0.0
  stop_at: null
  acceleration: 0.5
  wait: false
