"""The Gymnasium environment's judge of an agent's grasp, with the simulator's truth (like dgrasp.trial.recorder).

Success is `dgrasp evaluate`'s criterion (dgrasp.sim.moves.held): the object between the fingers and at least half
the lift height above its carrier. A drop: the object was lifted in the closed hand (1 cm or more above its rest)
and then left it. The recorder judges everything else (collisions, the object off the table, the sim-time budget).
"""

from __future__ import annotations

import numpy as np

from dgrasp.failures import Failure

LIFTED = 0.01  # m above its rest on the carrier: the object counts as lifted
DISTANCE_SCALE = 0.1  # m: the shaping's distance unit
VELOCITY_SCALE = 0.3  # m/s: the shaping's velocity-mismatch unit


class GraspJudge:
    """Looks at the world after each control tick."""

    def __init__(self, env, spec):
        self.env, self.spec = env, spec
        self.lifted = False
        self._last_hand: tuple[float, np.ndarray] | None = None

    def _height(self, world) -> float:
        """The object's height above its rest on the carrier (m)."""
        return float(world.object_state().position[2] - world.surface_z - self.spec.object.size / 2)

    def after_tick(self, closed: bool) -> tuple[Failure | None, str] | None:
        """None (carry on), (None, "") for a success, or (Failure.DROPPED, detail)."""
        from dgrasp.sim import moves

        world = self.env.world
        in_hand = closed and moves.object_in_hand(world, self.spec)
        if in_hand and moves.held(world, self.spec):
            return None, ""
        if in_hand and self._height(world) >= LIFTED:
            self.lifted = True
        elif self.lifted and not in_hand:
            return Failure.DROPPED, f"the object left the hand after it was lifted, at t = {world.t:.3f} s"
        return None

    def shaping_cost(self) -> float:
        """distance(grasp frame, object) / DISTANCE_SCALE + |v_grasp − v_object| / VELOCITY_SCALE, from the
        truth; the grasp frame's velocity is its displacement since the previous call over the time between."""
        world = self.env.world
        hand, _ = world.arm.ee_pose()
        obj = world.object_state()
        t = world.t
        v_hand = np.zeros(3)
        if self._last_hand is not None and t > self._last_hand[0]:
            v_hand = (hand - self._last_hand[1]) / (t - self._last_hand[0])
        self._last_hand = (t, hand)
        distance = float(np.linalg.norm(hand - obj.position))
        mismatch = float(np.linalg.norm(v_hand - obj.velocity))
        return distance / DISTANCE_SCALE + mismatch / VELOCITY_SCALE
