"""The arm's moves between pivots: a collision-free approach (RRTConnect, timed at the arm's
limits) and the waits until objects are at rest."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from reorient.planning.motion import (
    CollisionChecker,
    JointTrajectory,
    plan_rrtconnect,
    time_parameterize,
)
from reorient.planning.pivot import (
    PlanningFailure,
)
from reorient.rollout.controller import Controller
from reorient.rollout.judge import (
    PLAN_REST_ANG_SPEED,
    PLAN_REST_SPEED,
    PLAN_REST_TIMEOUT,
    PLAN_REST_WINDOW,
)
from reorient.rollout.results import Spans
from reorient.sim.scene import Scene

RRT_TIMEOUT = 2.0

#: How far past a joint limit the measured start of an approach may be and still be planned
#: from the limit itself [rad]. MuJoCo's joint limits are soft constraints: an arm sent to a
#: configuration on a limit (an IK solution with no joint clear of it) is held about 1e-6 rad
#: past it. Farther than this is not a tracking error and stays an error of the planner.
START_LIMIT_SLACK = 1e-3


#: Time step of the waits for rest [s].
REST_STEP = 0.05


def approach(
    scene: Scene,
    ctrl: Controller,
    q_goal: np.ndarray,
    seed: int,
    spans: Spans,
    check: Callable[[str, JointTrajectory], None] | None = None,
) -> float:
    """RRTConnect from the current configuration to ``q_goal`` and execute it, checked for
    collisions with the fingers as open as the gripper is commanded (``check`` sees its timed
    trajectory first, as ``"approach"``); returns the planning wall time [s]."""
    t0 = time.perf_counter()
    with spans("plan_approach_s"):
        checker = CollisionChecker(scene, ctrl.data)
        q_now = start_within_limits(scene.arm_q(ctrl.data), checker.lower, checker.upper)
        try:
            path = plan_rrtconnect(
                checker, q_now, q_goal, timeout=RRT_TIMEOUT, seed=seed,
                gripper_opening=ctrl.commanded_opening(),
            )  # fmt: skip
        except ValueError as err:  # start or goal in collision
            raise PlanningFailure("plan", str(err)) from None
        if path is None:
            raise PlanningFailure("plan", f"RRTConnect found no path in {RRT_TIMEOUT} s")
        traj = time_parameterize(path, ctrl.dt)
    planned = time.perf_counter() - t0
    if check is not None:
        check("approach", traj)
    ctrl.follow(traj)
    return planned


def start_within_limits(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The measured configuration ``q`` (7,) [rad] with each joint that is past a limit by at
    most ``START_LIMIT_SLACK`` put on the limit (the planner's joint space is closed at its
    limits); a joint farther out is left where it is, for the planner to reject."""
    slack = START_LIMIT_SLACK
    near = (q >= lower - slack) & (q <= upper + slack)
    return np.where(near, np.clip(q, lower, upper), q)


def wait_for_rest(
    scene: Scene, ctrl: Controller, objects: Sequence[int], step: float = REST_STEP
) -> float:
    """Hold the arm until the ``objects`` have stayed at rest for ``PLAN_REST_WINDOW`` (at most
    ``PLAN_REST_TIMEOUT``; see :mod:`reorient.rollout.judge`). Returns the simulated time waited
    [s]."""
    data = ctrl.data
    calm, t_start = 0.0, data.time
    while calm < PLAN_REST_WINDOW and data.time - t_start < PLAN_REST_TIMEOUT:
        ctrl.hold(step)
        speeds = [scene.object_velocity(data, i) for i in objects]
        still = all(
            np.linalg.norm(v) < PLAN_REST_SPEED and np.linalg.norm(w) < PLAN_REST_ANG_SPEED
            for v, w in speeds
        )
        calm = calm + step if still else 0.0
    return float(data.time - t_start)
