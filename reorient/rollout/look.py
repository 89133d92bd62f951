"""The robot's eyes during a scene (depth perception): the arm moved out of the overhead
camera's view, a look, the beliefs it leaves, and what counts as an object moved between two
looks."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reorient.geometry.objects import UPRIGHT_TOL_DEG, ObjectSpec
from reorient.perception.perceive import (
    Belief,
    Perceiver,
    body_frame_to_true,
    perceived_tilt_ok,
)
from reorient.planning.pivot import (
    PlanningFailure,
)
from reorient.rollout.controller import Controller
from reorient.rollout.moves import approach
from reorient.rollout.recording import RolloutRecorder
from reorient.rollout.results import Spans
from reorient.sim.panda import HOME_Q, look_q
from reorient.sim.scene import Scene

#: Largest joint difference [rad] at which the arm counts as in its look posture already.
LOOK_TOL = 0.01


#: A perceived object that moved more than this between two looks has moved [m] (twice
#: ``DISTURB_DISTANCE``: well above the estimates' noise of a few millimetres).
PERCEIVED_MOVE = 0.01


@dataclass
class Eyes:
    """Depth perception during a scene: the perceiver, the latest beliefs, the recording."""

    perceiver: Perceiver
    seed: int
    recorder: RolloutRecorder | None = None
    last: list[Belief | None] = field(default_factory=list)
    #: The arm's configuration before it last went to look: the IK's first seed, as without
    #: perception (a seed at the look posture, joint 1 near its limit, leads the solver astray).
    q_work: np.ndarray = field(default_factory=lambda: HOME_Q.copy())
    #: Whether ``last`` still shows the scene: nothing has moved since (the arm went to look
    #: and waited, and the objects were at rest).
    fresh: bool = False


def look(scene: Scene, ctrl: Controller, eyes: Eyes, spans: Spans) -> list[Belief | None]:
    """Move the arm out of the overhead camera's view (unless it is there; from where it is if
    no path is found), look, and keep the beliefs in ``eyes.last``.

    If an object of the scene's list is not seen, the arm may be hiding it (it stands behind
    the base, on one side, and its upper links hide some of the table beyond it from the
    camera): the arm goes to the mirrored look posture and looks once more, and each object
    keeps the belief of the look that saw the most of it."""
    q = scene.arm_q(ctrl.data)
    target = look_q(q)
    if np.abs(q - target).max() > LOOK_TOL:
        eyes.q_work = q
        with contextlib.suppress(PlanningFailure):
            approach(scene, ctrl, target, eyes.seed, spans)
    beliefs = look_here(ctrl, eyes, spans)
    if any(b is None for b in beliefs):
        with contextlib.suppress(PlanningFailure):
            approach(scene, ctrl, look_q(-target), eyes.seed + 1, spans)
            again = look_here(ctrl, eyes, spans)
            beliefs = [
                b if c is None or (b is not None and b.estimate.box.points >= c.estimate.box.points)
                else c
                for b, c in zip(beliefs, again, strict=True)
            ]  # fmt: skip
    eyes.last = beliefs
    eyes.fresh = True
    return eyes.last


def look_here(ctrl: Controller, eyes: Eyes, spans: Spans) -> list[Belief | None]:
    """One look from where the arm is (and its recording)."""
    with spans("perceive_s"):
        beliefs = eyes.perceiver.beliefs(ctrl.data)
    if eyes.recorder is not None and eyes.perceiver.last is not None:
        with spans("record_s"):
            eyes.recorder.log_look(ctrl.data, eyes.perceiver.last, beliefs)
    return beliefs


def believed(
    scene: Scene, data: Any, beliefs: Sequence[Belief | None]
) -> dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]]:
    """The collision checker's objects at their perceived poses (unseen ones where they are)."""
    return {
        k: (b.X_WO, body_frame_to_true(b.spec, b.X_WO, scene.object_pose(data, k)), b.spec)
        for k, b in enumerate(beliefs)
        if b is not None
    }


def perceived_moved(before: Belief | None, after: Belief | None) -> bool:
    """Whether an object moved between two looks, as the robot sees it: seen in one and not the
    other, or its box centre moved by more than ``PERCEIVED_MOVE``, or it stood up or fell."""
    if before is None or after is None:
        return (before is None) != (after is None)
    moved = np.linalg.norm(after.estimate.box.center - before.estimate.box.center)
    stood = perceived_tilt_ok(before, UPRIGHT_TOL_DEG) != perceived_tilt_ok(after, UPRIGHT_TOL_DEG)
    return bool(moved > PERCEIVED_MOVE or stood)
