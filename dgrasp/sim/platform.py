"""A moving robot base: the arm's URDF loaded with a floating base and carried along its BaseMotion by a fixed
constraint to the world whose pivot follows the motion every step (a kinematic platform; no teleport).

Frames: the table frame; the base translates only (its orientation stays the URDF's). Measured on the Panda at
0.1 m/s: the base follows the pivot within 0.1 mm and its orientation within 1e-4 rad while the arm moves
(tests/trial/test_mobile_trials.py).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from dgrasp.motion.odometry import BaseMotion

MAX_FORCE = 50_000.0  # N: the constraint's strength; far above what the arm's motors push back with
# Bullet's multibody constraint corrects ERP = 0.2 of its error per step (changeConstraint's erp does not reach it)
# and damps the base's velocity toward its static pivot, so a base moving at v trails its pivot by
# (1 − ERP)/ERP = 4 steps of motion: the pivot leads by that much.
LEAD_STEPS = 4.0


class Platform:
    """Drives `body` (loaded where its base is at t0, floating) along `motion`: update(t) before each step
    puts the constraint's pivot where the base is at the end of that step."""

    def __init__(self, client: BulletClient, body: int, motion: BaseMotion, t0: float, dt: float):
        self.client, self.body, self.motion, self.dt = client, body, motion, dt
        # Bullet's base frame is the base link's inertial frame: its position at home is where the pivot starts
        position, self.orientation = client.getBasePositionAndOrientation(body)
        self.home = np.asarray(position, dtype=float) - np.array([*motion.offset(t0), 0.0])
        self.constraint = client.createConstraint(
            body,
            -1,
            -1,
            -1,
            pb.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            self.pivot(t0).tolist(),
            [0, 0, 0, 1],
            self.orientation,
        )
        self.restart(t0)

    def pivot(self, t: float) -> np.ndarray:
        """Where the base is at trial time t (m, table frame)."""
        dx, dy = self.motion.offset(t)
        return self.home + np.array([dx, dy, 0.0])

    def restart(self, t0: float) -> None:
        """The base at rest where it is at t0, the pivot there (a reused world's next trial)."""
        self.update(t0 - self.dt)

    def update(self, t: float) -> None:
        """The step that starts at t (s): the base's velocity that of its motion at mid-step, the pivot where the
        base must be at t + dt."""
        vx, vy = self.motion.velocity_at(t + self.dt / 2)
        self.client.resetBaseVelocity(self.body, [float(vx), float(vy), 0.0], [0.0, 0.0, 0.0])
        lead = LEAD_STEPS * self.dt * np.array([*self.motion.velocity_at(t + self.dt), 0.0])
        pivot = (self.pivot(t + self.dt) + lead).tolist()
        self.client.changeConstraint(self.constraint, pivot, self.orientation, maxForce=MAX_FORCE)
