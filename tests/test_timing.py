"""Timing of the joint motions: the pivot, descent and retreat splines within the Panda's
limits times the safety factor, per-mode pivot speeds, the gripper's open without a settle."""

import numpy as np
import pytest

from reorient.planning.motion import (
    PANDA_ACCELERATION_LIMITS,
    PANDA_VELOCITY_LIMITS,
    SPEED_SCALE,
)
from reorient.planning.pivot import (
    MIN_PIVOT_DURATION,
    PIVOT_SPEEDS,
    dense_trajectory,
    joint_limited_duration,
    pivot_duration,
)
from reorient.sim.panda import HOME_Q

DT = 0.002


def _peak_ratios(q: np.ndarray, duration: float) -> tuple[float, float]:
    traj = dense_trajectory(q, duration, DT)
    vel = np.abs(traj.qd).max(axis=0) / (SPEED_SCALE * PANDA_VELOCITY_LIMITS)
    acc = np.abs(np.diff(traj.qd, axis=0) / DT).max(axis=0)
    return float(vel.max()), float((acc / (SPEED_SCALE * PANDA_ACCELERATION_LIMITS)).max())


@pytest.mark.parametrize("amplitude", [0.2, 1.5])
def test_joint_limited_duration_is_the_shortest_within_the_limits(amplitude):
    s = np.linspace(0.0, 1.0, 30)
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5  # quintic law, as the pivot's waypoints carry
    q = HOME_Q + amplitude * ramp[:, None] * np.array([0.2, -0.5, 0.3, 1.0, -0.4, 0.8, 0.6])
    T = joint_limited_duration(q)
    vel, acc = _peak_ratios(q, T)
    assert max(vel, acc) == pytest.approx(1.0, abs=0.02)  # one limit binds, exactly
    assert vel <= 1.01 and acc <= 1.02
    vel, acc = _peak_ratios(q, 0.9 * T)
    assert max(vel, acc) > 1.05  # any faster breaks a limit
    assert joint_limited_duration(q, speed_scale=1.0) < T


def test_pivot_duration_per_mode_with_the_joint_limits():
    theta = np.pi / 2
    for mode, speed in PIVOT_SPEEDS.items():
        assert pivot_duration(theta, mode) == pytest.approx(max(MIN_PIVOT_DURATION, theta / speed))
    assert pivot_duration(0.01, "slip") == MIN_PIVOT_DURATION
    fast = HOME_Q + np.linspace(0.0, 1.0, 20)[:, None] * np.array([0, 0, 0, 0, 0, 0, 3.0])
    assert pivot_duration(theta, "slip", fast) == pytest.approx(joint_limited_duration(fast))
    with pytest.raises(ValueError, match="valid modes"):
        pivot_duration(theta, "stiff")
