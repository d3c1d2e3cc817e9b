"""One trial: `env` (the environment a controller acts through: the world, the observer and the sim clock),
`observers` (what the robot sees), `recorder` (the trial's row, TrialResult), `run` (a trial from spec to row) and
`trace` (a trial's time series).

May import: controllers, sim, tpose, predict, planning, motion, spec, and dgrasp's shared modules.
"""
