"""The arm's Cartesian velocity layer: a grasp-frame velocity command becomes joint targets every physics step.

Resolved rate with a weighted, damped pseudo-inverse of the Jacobian at the commanded joints (on a kinematic
client, never the world's arm), the gripper kept pointing down by feedback on its tilt, and the joint velocity
limited in speed and acceleration (scaled uniformly, so the direction of motion is kept) within the joint range.
It runs in the arm's own control loop, one physics step behind its inputs; each step's Jacobian and forward
kinematics are charged to the trial's servo account.
"""

from __future__ import annotations

import time

import numpy as np

from dgrasp.planning.plans import rotation_error
from dgrasp.planning.rates import DAMPING, nearest_velocity

TILT_GAIN = 10.0  # 1/s: the tilt of the grasp frame from straight down is corrected at this rate
MARGIN = 0.95  # of the velocity and acceleration limits
YAW_SOFT = 0.01  # the yaw's least-squares weight when the whole twist is beyond the limits
# rad: the commanded joints brake to rest this far inside the URDF range, for the measured joints' lead over the
# commands; a joint that reaches its range's end stops dead there. A wider margin takes reach from the tracking
# reference (CHANGELOG.md says what was measured).
RANGE_MARGIN = 0.005


class VelocityServo:
    """Integrates the commanded joints q_c, qd_c from a grasp-frame twist; `step()` returns one step's targets."""

    def __init__(self, solver, limits, ledger, q, qd, dt: float):
        self.solver, self.limits, self.ledger, self.dt = solver, limits, ledger, dt
        self.q, self.qd = np.asarray(q, dtype=float).copy(), np.asarray(qd, dtype=float).copy()
        self.linear = np.zeros(3)
        self.yaw_rate = 0.0

    def set(self, linear, yaw_rate: float) -> None:
        """The grasp frame's commanded linear velocity (m/s, table frame) and yaw rate (rad/s)."""
        self.linear, self.yaw_rate = np.asarray(linear, dtype=float), float(yaw_rate)

    def _within_limits(self, J: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """Joint velocities for `twist` within MARGIN of the limits, nearest the current ones (the null space is not
        swung about). Position comes first: when the whole twist is too fast, the yaw becomes a soft task (a
        least-squares weight of YAW_SOFT, followed as far as it is cheap), and only if that is still too fast is
        everything scaled down together."""
        v_max = self.limits.v_max
        qd = nearest_velocity(J, twist, v_max, self.limits.a_max, self.qd, MARGIN)
        if qd is not None:
            return qd
        weights = np.array([1.0, 1.0, 1.0, 1.0, 1.0, YAW_SOFT])
        A = J.T @ (weights[:, None] * J) + DAMPING**2 * np.diag(1.0 / v_max**2)
        qd = np.linalg.solve(A, J.T @ (weights * twist))
        ratio = float(np.max(np.abs(qd) / v_max))
        return qd * (MARGIN / ratio) if ratio > MARGIN else qd

    def _braking(self, qd: np.ndarray) -> np.ndarray:
        """qd limited, joint by joint, to what still stops RANGE_MARGIN before the joint's range ends at MARGIN of
        its acceleration: |qd| ≤ √(2 a d) towards a stop d radians away."""
        lim = self.limits
        room_up = np.maximum(lim.upper - RANGE_MARGIN - self.q, 0.0)
        room_down = np.maximum(self.q - lim.lower - RANGE_MARGIN, 0.0)
        a = MARGIN * lim.a_max
        return np.minimum(np.maximum(qd, -np.sqrt(2 * a * room_down)), np.sqrt(2 * a * room_up))  # np.clip's result

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """Advance the commanded joints by one physics step; returns this step's (q, qd) targets."""
        start, dt = time.perf_counter(), self.dt
        _, quaternion = self.solver.forward(self.q)
        J = self.solver.jacobian(self.q)
        down = rotation_error(quaternion, _down_with_same_yaw(quaternion))
        twist = np.concatenate([self.linear, TILT_GAIN * down[:2], [self.yaw_rate]])
        lim = self.limits
        qd = self._within_limits(J, twist)
        qd = self._braking(qd)
        change = qd - self.qd
        over = float(np.max(np.abs(change) / (MARGIN * lim.a_max * dt)))
        qd = self.qd + (change / over if over > 1 else change)  # scaled together: the direction is kept
        # and again joint by joint, within the full acceleration limit: the common scaling may have left a joint too
        # fast to stop before its range ends (a joint that reaches it stops dead: measured peaks of 2.7x the limit)
        step = lim.a_max * dt
        self.qd = np.minimum(np.maximum(self._braking(qd), self.qd - step), self.qd + step)
        self.q = np.minimum(np.maximum(self.q + self.qd * dt, lim.lower), lim.upper)
        self.ledger.charge_servo(time.perf_counter() - start)
        return self.q.copy(), self.qd.copy()


def _down_with_same_yaw(quaternion) -> tuple[float, float, float, float]:
    """The straight-down orientation with the same yaw as `quaternion` (x, y, z, w): the tilt-free target."""
    x, y, z, w = (float(v) for v in quaternion)
    # the grasp frame's x axis in the table frame, from the rotation matrix's first column
    ax, ay = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    yaw = float(np.arctan2(ay, ax))
    c, s = np.cos(yaw / 2), np.sin(yaw / 2)
    return (float(c), float(s), 0.0, 0.0)
