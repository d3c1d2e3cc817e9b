"""What the world tests share: a World's state, step by step."""

import numpy as np


def trajectory(world, steps: int) -> np.ndarray:
    """The object's pose and velocity and the arm's joint states after each of `steps` steps."""
    out = []
    for _ in range(steps):
        world.step()
        pos, quat = world.client.getBasePositionAndOrientation(world.object)
        vel, spin = world.client.getBaseVelocity(world.object)
        out.append([*pos, *quat, *vel, *spin, *world.arm.q(), *world.arm.qd(), world.arm.finger_opening()])
    return np.array(out)
