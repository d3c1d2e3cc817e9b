"""What the robot plans, as pure numpy: the interception planner (`interception`) over its move-time tables, arm
motions (`plans`: joint trapezoids and their timing in `trapezoid`, online trajectories in `otg`), grasp synthesis
(`grasp`), the close (`closing`), the compute ledger that charges thinking to the sim clock (`compute`) and the
rates the controllers aim at (`rates`).

May import: motion, predict, spec, and dgrasp's shared modules.
"""
