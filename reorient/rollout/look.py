"""The robot's eyes during a scene (depth perception): the arm moved out of the overhead
camera's view, a look, the beliefs it leaves, and what counts as an object moved between two
looks."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reorient.geometry.edges import GRASP_MARGIN, GRIPPER_MAX_OPENING
from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import UPRIGHT_TOL_DEG, ObjectSpec, object_box
from reorient.perception.perceive import (
    Belief,
    Perceiver,
    body_frame_to_true,
    perceived_tilt_ok,
)
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import (
    PlanningFailure,
)
from reorient.rollout.controller import Controller
from reorient.rollout.moves import approach
from reorient.rollout.recording import RolloutRecorder
from reorient.rollout.results import Spans
from reorient.sim.cameras import CAMERA_FOVY, CAMERA_RESOLUTION, camera_pose
from reorient.sim.panda import HOME_Q, look_q
from reorient.sim.scene import Scene

#: Largest joint difference [rad] at which the arm counts as in its look posture already.
LOOK_TOL = 0.01


#: A belief with a pivot from where it rests whose grasp width is within this of the gripper's
#: limit (``GRIPPER_MAX_OPENING - GRASP_MARGIN``), either side, is looked at again with the wrist
#: camera [m]: the overhead camera's pixel is 3.2 mm on the table, and a box at the 70 mm limit
#: seen a millimetre or two wider has no graspable edge.
GRASP_LIMIT_BAND = 0.003
#: The wrist camera looks from at least this far above the object's top [m] (the D405's range
#: starts at 7 cm; closer, the fingers fill the image).
SECOND_LOOK_MIN_DISTANCE = 0.18
#: The whole object and this much around it fill the wrist camera's image [m].
SECOND_LOOK_MARGIN = 0.03
#: An object with no model is looked at from at least this far above its top [m]: the view
#: rays past its sides leave a shadow around it of its height times their slope (a 7 cm tall
#: object 8 cm wide seen from 0.35 m: 8 mm each side), which the hull keeps.
SEEN_HULL_LOOK_DISTANCE = 0.35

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
        k: (b.X_WO, _checker_frame(b, scene.object_pose(data, k)), b.spec)
        for k, b in enumerate(beliefs)
        if b is not None
    }


def _checker_frame(b: Belief, X_true: np.ndarray) -> np.ndarray:
    """The frame the collision checker relabels the belief's body frame with: a seen hull is
    checked as its own box (:func:`reorient.planning.motion.CollisionChecker`), in its own frame;
    a known object's body frame is relabelled as the object's own."""
    return np.eye(4) if b.spec.is_seen_hull else body_frame_to_true(b.spec, b.X_WO, X_true)


def perceived_moved(before: Belief | None, after: Belief | None) -> bool:
    """Whether an object moved between two looks, as the robot sees it: seen in one and not the
    other, or its box centre moved by more than ``PERCEIVED_MOVE``, or it stood up or fell."""
    if before is None or after is None:
        return (before is None) != (after is None)
    moved = np.linalg.norm(after.estimate.box.center - before.estimate.box.center)
    stood = perceived_tilt_ok(before, UPRIGHT_TOL_DEG) != perceived_tilt_ok(after, UPRIGHT_TOL_DEG)
    return bool(moved > PERCEIVED_MOVE or stood)


def needs_second_look(b: Belief) -> bool:
    """Whether the belief's uncertainty matters to its pivot: a pivot from the resting pose it
    is believed on needs a grasp within ``GRASP_LIMIT_BAND`` of the gripper's limit; or it is
    the hull of an object with no model, which one camera's slanted shadow skews."""
    if b.spec.is_seen_hull:
        return b.looks < 2
    model = object_model(b.spec)
    pose = model.resting_pose(b.X_WO[:3, :3])
    limit = GRIPPER_MAX_OPENING - GRASP_MARGIN
    return any(
        abs(p.width - limit) <= GRASP_LIMIT_BAND
        for p in model.graph.pivots
        if p.source == pose.index
    )


def second_look_pose(
    scene: Scene, data: Any, b: Belief, least: float = SECOND_LOOK_MIN_DISTANCE
) -> np.ndarray:
    """The tcp pose from which the wrist camera looks straight down at the believed object, its
    longer side along the image's wider axis, high enough for the whole object and
    ``SECOND_LOOK_MARGIN`` around it to fit the image (at least ``least`` above its top), (4, 4)."""
    box = object_box(b.spec, b.X_WO)
    R, ext = box.R_WB, np.asarray(box.extents, dtype=float)
    horiz = sorted((k for k in range(3) if abs(R[2, k]) < np.sqrt(0.5)), key=lambda k: -ext[k])
    along = R[:, horiz[0]] * [1.0, 1.0, 0.0]
    along /= np.linalg.norm(along)
    w, h = CAMERA_RESOLUTION["wrist"]
    tan_y = np.tan(np.radians(CAMERA_FOVY["wrist"]) / 2)
    tan_x = tan_y * w / h
    distance = max(
        least,
        (0.5 * ext[horiz[0]] + SECOND_LOOK_MARGIN) / tan_x,
        (0.5 * ext[horiz[1]] + SECOND_LOOK_MARGIN) / tan_y,
    )
    X_WC = np.eye(4)  # the camera looks along its -z: world down
    z = np.array([0.0, 0.0, 1.0])
    X_WC[:3, :3] = np.column_stack([along, np.cross(z, along), z])
    X_WC[:3, 3] = [*box.center[:2], box.vertices[:, 2].max() + distance]
    X_C_tcp = np.linalg.inv(camera_pose(scene.model, data, "wrist")) @ scene.tcp_pose(data)
    return X_WC @ X_C_tcp


def second_look(
    scene: Scene, ctrl: Controller, eyes: Eyes, ik: PandaIK, i: int, spans: Spans
) -> Belief | None:
    """Move the wrist camera above object ``i`` (:func:`second_look_pose`), look with it, and
    return the belief fused from both looks (kept in ``eyes.last``), or None where the pose has
    no IK solution, no path leads there, or the wrist camera sees too little of the object. An
    object with no model is looked at from ``SEEN_HULL_LOOK_DISTANCE`` above, or where the arm
    cannot reach that high over it (far from the base), from ``SECOND_LOOK_MIN_DISTANCE``."""
    b = eyes.last[i]
    assert b is not None
    heights = (SEEN_HULL_LOOK_DISTANCE,) if b.spec.is_seen_hull else ()
    for least in (*heights, SECOND_LOOK_MIN_DISTANCE):
        X = second_look_pose(scene, ctrl.data, b, least)
        sol = ik.solve_with_seeds(X, [eyes.q_work, scene.arm_q(ctrl.data)])
        if not sol.success:
            continue
        try:
            approach(scene, ctrl, sol.q, eyes.seed + 3, spans)
        except PlanningFailure:
            continue
        break
    else:
        return None
    eyes.fresh = False  # the arm is in the overhead camera's view
    with spans("perceive_s"):
        fused = eyes.perceiver.second_look(ctrl.data, b)
    if fused is not None:
        eyes.last[i] = fused
        if eyes.recorder is not None and eyes.perceiver.last is not None:
            with spans("record_s"):
                eyes.recorder.log_look(ctrl.data, eyes.perceiver.last, eyes.last)
    return fused
