"""dgrasp as a Gymnasium environment (the optional extra `gym`): `import dgrasp.gym` registers
`dgrasp/DynamicGrasp-v0`; `gymnasium.make("dgrasp/DynamicGrasp-v0", spec="experiments/linear.yaml",
overrides={"path.speed": 0.3})`. See docs/gym.md.

May import: trial, controllers, sim, tpose, predict, planning, motion, spec, and dgrasp's shared modules.
"""

from __future__ import annotations

import gymnasium

from dgrasp.gym.dynamic_grasp import DynamicGraspEnv, resolve_spec

ENV_ID = "dgrasp/DynamicGrasp-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="dgrasp.gym.dynamic_grasp:make_env", nondeterministic=False)

__all__ = ["ENV_ID", "DynamicGraspEnv", "resolve_spec"]
