"""What a rollout returns: one judged :class:`ObjectResult` per object, the scene's
:class:`SceneResult` with its wall time split into :data:`TIMING_SPANS`, and the starting pose
statistics of every row (:func:`initial_pose_stats`)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.perception.perceive import (
    Belief,
)
from reorient.planning.pivot import (
    Candidate,
    PivotPlan,
)
from reorient.rollout.controller import Trace
from reorient.rollout.judge import (
    TrialMetrics,
    tilt_deg,
)
from reorient.sim.scene import Scene

#: ``disturbed_by`` of an object moved by the arm's way home after the last object.
HOME_MOVE = -1


#: Estimate error keys of a row (None without depth perception).
EST_KEYS = (
    "est_center_error_m",
    "est_yaw_error_deg",
    "est_up_error_deg",
    "est_extent_error_m",
    "est_turn_error_deg",
    "seen_volume_ratio",
    "seen_outside_m",
)


@dataclass(frozen=True)
class Considered:
    """A grasp the planner considered for an object during its handling (the learning data's
    unit, :mod:`reorient.evaluation.dataset`).

    Attributes:
        attempt: The object's attempt it was planned in (1: the first; retries count on).
        pivot: Pivots of its plan executed before it (0: the first pivot).
        candidate: The grasp and the planner's verdict.
        executed: Whether its pivot was executed (the chosen grasp of a plan whose approach
            found a path).
    """

    attempt: int
    pivot: int
    candidate: Candidate
    executed: bool = False


@dataclass
class ObjectResult:
    """The outcome for one object of a scene.

    Attributes:
        index: Object index in the scene.
        kind: Object kind.
        label: Human-readable object description.
        mode: Grasp model.
        metrics: The final judgement (success, failure, errors).
        edge: Pivot edge used (-1 if none).
        theta_deg: Pivot angle [deg] (nan if none).
        detail: Why it failed, in words ("" on success).
        plan_s: Wall time spent planning [s].
        sim_s: Simulated time spent on this object [s].
        wall_s: Wall time spent on this object [s].
        extras: Path statistics (manipulability, wrist rotation, clearance, ...).
        plan: The plan, when one was found.
        pivot_trace: Actual tcp and object poses during the pivot, when executed.
        failure: Label from planning or execution ("" if none); the final judgement decides.
        X_WO_initial: Object pose after the scene settled, before anything moved, (4, 4).
        interim_success: Whether the object passed the success test after its own pivot.
        X_WO_goal: The pose it is judged against: the plan's goal, or where it stood when its
            turn came if another object's pivot had stood it up; None if never planned.
        attempts: How many times it was planned (1 + retries; 0: not tried).
        grasps_tried: Grasps planned over all its attempts (IK along the path and collision
            checks, each edge's family of closing directions and pitches, until one works).
        cycle_s: The robot's simulated time for it, from the start of its approach to the end
            of its retreat [s] (planning excluded); None if nothing was executed.
        disturbed_by: Index of the object being handled when this one, having passed its own
            check after its pivot, was moved (or knocked off the table) (``HOME_MOVE``, -1: by
            the arm's way home after the last object), None if it never was.
        blockers: The other objects its last planning failure's collision checks met.
        pushes: Pushes made to free its grasp (:mod:`reorient.rollout.push`).
        limit_ratio: The worst ratio to one of the Panda's published limits over the motions
            executed for it (1 is the limit), None if none was.
        limit_worst: That limit, joint and motion, e.g. ``"jerk joint 6: 0.83 (pivot)"``.
        perception: Where the planner's poses came from: ``truth`` or ``depth``.
        belief: With depth perception, what the robot saw of it when it was last planned.
        est_errors: That belief's errors against the true pose then (``EST_KEYS``), empty if
            none.
        perceived_success: With depth perception, the robot's own check after its pivot (seen
            upright at the goal), None if not made.
        unknown: Whether the robot was not told its kind (``unknown:<kind>``): it plans from the
            hull of what it sees.
        goal_up_O: For an object with no model, the body axis its goal puts up (the true
            mesh's resting face the goal matches, :func:`reorient.rollout.judge.goal_face_up_O`),
            which the judgement reads in place of its kind's upright axes; None otherwise.
    """

    index: int
    kind: str
    label: str
    mode: str
    X_WO_initial: np.ndarray
    metrics: TrialMetrics | None = None
    edge: int = -1
    theta_deg: float = float("nan")
    detail: str = ""
    plan_s: float = 0.0
    sim_s: float = 0.0
    wall_s: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)
    plan: PivotPlan | None = None
    pivot_trace: Trace | None = None
    failure: str = ""
    interim_success: bool = False
    X_WO_goal: np.ndarray | None = None
    attempts: int = 0
    grasps_tried: int = 0
    cycle_s: float | None = None
    disturbed_by: int | None = None
    blockers: frozenset[int] = frozenset()
    pushes: int = 0
    limit_ratio: float | None = None
    limit_worst: str | None = None
    perception: str = "truth"
    belief: Belief | None = None
    est_errors: dict[str, float] = field(default_factory=dict)
    perceived_success: bool | None = None
    unknown: bool = False
    goal_up_O: np.ndarray | None = None
    #: With depth perception, the beliefs of all objects at its last attempt (for retries).
    seen: list[Belief | None] = field(default_factory=list)
    #: Pivots executed (a YCB scan's plan through its pivot graph may take several).
    pivots: int = 0
    #: Every grasp its planning considered, in order, with the verdicts (:class:`Considered`).
    candidates: list[Considered] = field(default_factory=list)


#: The spans of :attr:`SceneResult.timings`, in the order of a scene.
TIMING_SPANS = (
    "build_s",  # build_scene and its MjData (and the IK solver when none is given)
    "settle_s",  # objects dropped and settled before anything moves
    "plan_pivot_s",  # plan_pivot: edge, screw, grasp, IK, collision checks
    "plan_approach_s",  # RRTConnect and ruckig timing of the approaches (and the way home)
    "mj_step_s",  # inside mujoco.mj_step
    "callbacks_s",  # per-step callbacks: Rerun state logging, video frames
    "record_s",  # Rerun plan logging, closing the recording and the video
    "judge_s",  # slip / edge-slide checks, hand clearance, the interim and final judgements
    "perceive_s",  # depth perception: rendering, segmentation, estimation
    "other_s",  # the rest: the controller's Python loop, tracing, waits for rest
)


class Spans:
    """Wall time per named span [s], accumulated: ``with spans("judge_s"): ...``."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(TIMING_SPANS, 0.0)

    @contextlib.contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] += time.perf_counter() - t0


@dataclass
class SceneResult:
    """All objects of one scene, and the scene itself (for plots and notebooks).

    Attributes:
        scene: The scene that was run.
        objects: One judged result per object, in scene order.
        wall_s: Wall time of the whole scene [s].
        sim_s: Simulated time [s].
        timings: Wall time per span of :data:`TIMING_SPANS` [s]; they add up to ``wall_s``.
        steps: Physics steps taken.
    """

    scene: Scene
    objects: list[ObjectResult]
    wall_s: float
    sim_s: float
    timings: dict[str, float] = field(default_factory=dict)
    steps: int = 0


def lying_stats(obj: ObjectSpec, X_WO: np.ndarray) -> dict[str, float]:
    """Where and how an object lies: the first five keys of :func:`initial_pose_stats`."""
    up = obj.upright_axes_W(X_WO)[0]
    z = object_box(obj, X_WO).vertices[:, 2]
    return {
        "initial_x_m": float(X_WO[0, 3]),
        "initial_y_m": float(X_WO[1, 3]),
        "initial_heading_deg": float(np.degrees(np.arctan2(up[1], up[0]))),
        "initial_tilt_deg": tilt_deg(obj, X_WO),
        "initial_height_m": float(z.max() - z.min()),
    }


def initial_pose_stats(obj: ObjectSpec, X_WO: np.ndarray) -> dict[str, float | int | None]:
    """Where and how an object lies before it is moved, for failure maps.

    ``initial_x_m``, ``initial_y_m``: its origin on the table [m] (world, robot base at 0);
    ``initial_heading_deg``: the direction in the table plane of its first upright axis (the axis
    that should end up vertical), ``atan2(y, x)`` in (-180, 180] [deg] (0: pointing away from the
    base along +x); ``initial_tilt_deg``: its tilt from upright [deg]; ``initial_height_m``:
    its height as it lies, the vertical extent of its planning box [m]; and its resting pose in
    its pivot graph, for every object however it was placed: ``initial_pose_index``,
    ``initial_pose_probability``, and ``planned_pivots``, the graspable pivots from it to upright
    (None: unreachable).
    """
    stats: dict[str, float | int | None] = {**lying_stats(obj, X_WO)}
    shape = object_model(obj)
    pose = shape.resting_pose(X_WO[:3, :3])
    plan = shape.graph.plan(pose.index)
    stats["initial_pose_index"] = pose.index
    stats["initial_pose_probability"] = pose.probability
    stats["planned_pivots"] = None if plan is None else len(plan)
    return stats
