"""Running one scene: each object pivoted in turn, then every object judged at the end.

Per object: plan the pivot (:mod:`reorient.planning.pivot`), plan a collision-free approach to
the pregrasp with RRTConnect (:mod:`reorient.planning.motion`), then execute in MuJoCo: approach,
straight descent, close, pivot, open, retreat, and hold 1 s. A failure (no edge, no IK, no path,
slip, edge slide) is recorded with its label and the scene goes on with the next object. When all
are done the arm returns home, the scene is simulated 1 s more, and each object is judged by
:func:`reorient.rollout.judge.judge`; an object that had passed its own check after its pivot and
was then moved by another object's handling (or the arm's way home) and fails at the end is
labelled ``disturbed``; every other failure keeps its own label.

With depth perception (``perception=PerceptionConfig("depth")``) the robot plans from what the
overhead camera shows (:mod:`reorient.perception.perceive`): before each object it moves the arm
out of the camera's view (:func:`reorient.sim.panda.look_q`), waits for rest, looks, and plans
from its belief of the object (size and pose) in a collision checker whose objects stand at their
perceived poses. Its decisions read the belief too: an object seen upright is not handled, one
not seen is a ``perception`` failure (planned again, like a planning failure, once a neighbour
has moved), and the order of handling comes from the first look. After each pivot it looks
again and makes its own success check on what it sees (``perceived_success``); the judgement
stays on the true state, against the plan's goal (which carries the perception's error).
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from reorient.geometry.edges import GRIPPER_MAX_OPENING, choose_pivot_edge
from reorient.geometry.footprint import footprint, polygon_gap, rectangle
from reorient.geometry.mesh_object import mesh_object
from reorient.geometry.objects import UPRIGHT_TOL_DEG, YCB_KINDS, ObjectSpec, object_box
from reorient.perception.perceive import (
    Belief,
    Perceiver,
    PerceptionConfig,
    belief_errors,
    body_frame_to_true,
    perceived_success,
    perceived_tilt_ok,
)
from reorient.planning.grasp import GRASP_PITCHES, grasp_candidates
from reorient.planning.ik import PandaIK
from reorient.planning.motion import CollisionChecker, plan_rrtconnect, time_parameterize
from reorient.planning.pivot import (
    PIVOT_MODES,
    PivotPlan,
    PlanningFailure,
    dense_trajectory,
    plan_pivot,
)
from reorient.rollout.controller import Controller, Trace, settle
from reorient.rollout.judge import (
    EXCLUDED_LABELS,
    GOAL_DISTANCE,
    PLAN_REST_ANG_SPEED,
    PLAN_REST_SPEED,
    PLAN_REST_TIMEOUT,
    PLAN_REST_WINDOW,
    TrialMetrics,
    disturbed,
    judge,
    judge_pivot,
    tilt_deg,
)
from reorient.rollout.progress import ProgressBar
from reorient.rollout.recording import RolloutRecorder
from reorient.rollout.video import VideoRecorder
from reorient.sim.clearance import CLEARANCE_EVERY
from reorient.sim.panda import FINGER_JOINTS, HOME_Q, look_q
from reorient.sim.physics import Physics, PoseNoise
from reorient.sim.sampling import CLEARANCE, PlacedObject
from reorient.sim.scene import Scene, build_scene

#: Simulated time after the whole scene before judging [s] (at least 1 s, as the metric requires).
FINAL_HOLD = 1.0
#: Hold after each retreat before the interim check [s] (the object has come to rest by then in
#: the slip and rigid rollouts alike; the next object's plan waits for rest anyway).
OBJECT_HOLD = 0.5
RRT_TIMEOUT = 2.0
#: Time step of the waits for rest [s].
REST_STEP = 0.05
#: Rounds of planning again, after every object has been tried, for objects whose planning
#: failed with one of ``RETRY_FAILURES`` when another object has moved since (a neighbour stood
#: up can free a grasp or path).
RETRY_ROUNDS = 2
#: ``disturbed_by`` of an object moved by the arm's way home after the last object.
HOME_MOVE = -1
RETRY_FAILURES = ("ik", "plan", "perception")
#: Estimate error keys of a row (None without depth perception).
EST_KEYS = ("est_center_error_m", "est_yaw_error_deg", "est_up_error_deg", "est_extent_error_m")
#: Half the side of the square kept free around a grasp point for the fingers [m]: half the
#: opening plus the fingers' thickness.
GRASP_REACH = 0.5 * GRIPPER_MAX_OPENING + 0.02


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
        perception: Where the planner's poses came from: ``truth`` or ``depth``.
        belief: With depth perception, what the robot saw of it when it was last planned.
        est_errors: That belief's errors against the true pose then (``EST_KEYS``), empty if
            none.
        perceived_success: With depth perception, the robot's own check after its pivot (seen
            upright at the goal), None if not made.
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
    perception: str = "truth"
    belief: Belief | None = None
    est_errors: dict[str, float] = field(default_factory=dict)
    perceived_success: bool | None = None
    #: With depth perception, the beliefs of all objects at its last attempt (for retries).
    seen: list[Belief | None] = field(default_factory=list)
    #: Pivots executed (a YCB scan's plan through its pivot graph may take several).
    pivots: int = 0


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


def initial_pose_stats(
    obj: ObjectSpec, X_WO: np.ndarray, resting: bool = False
) -> dict[str, float | int | None]:
    """Where and how an object lies before it is moved, for failure maps.

    ``initial_x_m``, ``initial_y_m``: its origin on the table [m] (world, robot base at 0);
    ``initial_heading_deg``: the direction in the table plane of its first upright axis (the axis
    that should end up vertical), ``atan2(y, x)`` in (-180, 180] [deg] (0: pointing away from the
    base along +x); ``initial_tilt_deg``: its tilt from upright [deg]; ``initial_height_m``:
    its height as it lies, the vertical extent of its planning box [m]. For a YCB scan beyond the
    bottle, and for any object put on one of its resting poses (``resting``:
    :attr:`reorient.sim.sampling.PlacedObject.resting`), also its resting pose in its pivot graph:
    ``initial_pose_index``, ``initial_pose_probability``, and ``planned_pivots``, the graspable
    pivots from it to upright (None: unreachable). The row has them null for the others, which
    take the single pivot of every ``--initial lying`` study.
    """
    up = obj.upright_axes_W(X_WO)[0]
    z = object_box(obj, X_WO).vertices[:, 2]
    stats: dict[str, float | int | None] = {
        "initial_x_m": float(X_WO[0, 3]),
        "initial_y_m": float(X_WO[1, 3]),
        "initial_heading_deg": float(np.degrees(np.arctan2(up[1], up[0]))),
        "initial_tilt_deg": tilt_deg(obj, X_WO),
        "initial_height_m": float(z.max() - z.min()),
    }
    if obj.kind in YCB_KINDS or resting:
        shape = mesh_object(obj)
        pose = shape.resting_pose(X_WO[:3, :3])
        plan = shape.graph.plan(pose.index)
        stats["initial_pose_index"] = pose.index
        stats["initial_pose_probability"] = pose.probability
        stats["planned_pivots"] = None if plan is None else len(plan)
    return stats


def _hand_clearance(plan: PivotPlan, table_z: float) -> dict[str, float]:
    """Height of the lowest point of the hand and finger collision geoms above the table along
    the planned pivot [m]: its minimum (``hand_clearance_m``) and at the end of the pivot
    (``hand_clearance_end_m``), see :meth:`reorient.planning.pivot.PivotPlan.hand_lowest_z`.

    The minimum is usually where the fingers close on the object, before anything has turned, so
    it is the same for both grasp models; the end value shows where the turned hand has gone.
    The planned configurations stand in for the executed ones (the trace holds poses, not joint
    positions, and the servos track the plan closely: see docs/history.md, Servo feed-forward),
    checked at every third waypoint (timings: see docs/history.md, Hand clearance from the plan).
    """
    _, z = plan.hand_lowest_z(CLEARANCE_EVERY)
    return {
        "hand_clearance_m": float(z.min() - table_z),
        "hand_clearance_end_m": float(z[-1] - table_z),
    }


#: How a longer plan's pivots combine each path key of a row (``rows.TrialRow``): the worst
#: of any pivot, the travels summed; the rest (``hand_clearance_end_m``) the last pivot's.
_PIVOT_COMBINE = {
    "grasp_drift_m": np.fmax,
    "grasp_turn_deg": np.fmax,
    "edge_slide_m": np.fmax,
    "min_tcp_height_m": np.fmin,
    "manipulability_min": np.fmin,
    "hand_clearance_m": np.fmin,
    "wrist_rotation_deg": np.add,
    "joint_travel_deg": np.add,
}


def _add_pivot_stats(extras: dict[str, Any], stats: dict[str, float]) -> None:
    """Fold one executed pivot's path keys into an object's ``extras`` (:data:`_PIVOT_COMBINE`),
    each pivot's drift kept in ``pivot_drift_m``."""
    first = "pivot_drift_m" not in extras
    for key, value in stats.items():
        combine = _PIVOT_COMBINE.get(key)
        extras[key] = value if first or combine is None else float(combine(extras[key], value))
    extras["pivot_drift_m"] = [*extras.get("pivot_drift_m", []), stats["grasp_drift_m"]]


def _approach(scene: Scene, ctrl: Controller, q_goal: np.ndarray, seed: int, spans: Spans) -> float:
    """RRTConnect from the current configuration to ``q_goal`` and execute it; returns the
    planning wall time [s]."""
    t0 = time.perf_counter()
    with spans("plan_approach_s"):
        checker = CollisionChecker(scene, ctrl.data)
        q_now = scene.arm_q(ctrl.data)
        try:
            path = plan_rrtconnect(checker, q_now, q_goal, timeout=RRT_TIMEOUT, seed=seed)
        except ValueError as err:  # start or goal in collision
            raise PlanningFailure("plan", str(err)) from None
        if path is None:
            raise PlanningFailure("plan", f"RRTConnect found no path in {RRT_TIMEOUT} s")
        traj = time_parameterize(path, ctrl.dt)
    planned = time.perf_counter() - t0
    ctrl.follow(traj)
    return planned


def _wait_for_rest(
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


#: Largest joint difference [rad] at which the arm counts as in its look posture already.
LOOK_TOL = 0.01
#: A perceived object that moved more than this between two looks has moved [m] (twice
#: ``DISTURB_DISTANCE``: well above the estimates' noise of a few millimetres).
PERCEIVED_MOVE = 0.01


@dataclass
class _Eyes:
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


def _look(scene: Scene, ctrl: Controller, eyes: _Eyes, spans: Spans) -> list[Belief | None]:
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
            _approach(scene, ctrl, target, eyes.seed, spans)
    beliefs = _look_here(ctrl, eyes, spans)
    if any(b is None for b in beliefs):
        with contextlib.suppress(PlanningFailure):
            _approach(scene, ctrl, look_q(-target), eyes.seed + 1, spans)
            again = _look_here(ctrl, eyes, spans)
            beliefs = [
                b if c is None or (b is not None and b.estimate.box.points >= c.estimate.box.points)
                else c
                for b, c in zip(beliefs, again, strict=True)
            ]  # fmt: skip
    eyes.last = beliefs
    eyes.fresh = True
    return eyes.last


def _look_here(ctrl: Controller, eyes: _Eyes, spans: Spans) -> list[Belief | None]:
    """One look from where the arm is (and its recording)."""
    with spans("perceive_s"):
        beliefs = eyes.perceiver.beliefs(ctrl.data)
    if eyes.recorder is not None and eyes.perceiver.last is not None:
        with spans("record_s"):
            eyes.recorder.log_look(ctrl.data, eyes.perceiver.last, beliefs)
    return beliefs


def _believed(
    scene: Scene, data: Any, beliefs: Sequence[Belief | None]
) -> dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]]:
    """The collision checker's objects at their perceived poses (unseen ones where they are)."""
    return {
        k: (b.X_WO, body_frame_to_true(b.spec, b.X_WO, scene.object_pose(data, k)), b.spec)
        for k, b in enumerate(beliefs)
        if b is not None
    }


def _perceived_moved(before: Belief | None, after: Belief | None) -> bool:
    """Whether an object moved between two looks, as the robot sees it: seen in one and not the
    other, or its box centre moved by more than ``PERCEIVED_MOVE``, or it stood up or fell."""
    if before is None or after is None:
        return (before is None) != (after is None)
    moved = np.linalg.norm(after.estimate.box.center - before.estimate.box.center)
    stood = perceived_tilt_ok(before, UPRIGHT_TOL_DEG) != perceived_tilt_ok(after, UPRIGHT_TOL_DEG)
    return bool(moved > PERCEIVED_MOVE or stood)


def _reorient_one(
    scene: Scene,
    ctrl: Controller,
    ik: PandaIK,
    res: ObjectResult,
    mode: str,
    edge: int | None,
    timing: str,
    seed: int,
    spans: Spans,
    pose_noise: PoseNoise | None,
    eyes: _Eyes | None = None,
    up_axes_W: np.ndarray | None = None,
) -> None:
    """Plan and execute one pivot of object ``res.index``: to upright, or with ``up_axes_W`` to
    bring one of those world directions vertical (a pivot of a longer plan).

    A pivot of a longer plan is judged by where it leaves the object, since the next pivot is
    planned from there (:func:`_next_pivot`: a pose from which no plan leads upright is
    ``no_edge``): its grasp may drift or its edge slide without a ``slip`` or ``edge_slide``
    label (the row's ``detail`` says so). Such a pivot often rolls the object over a rounded strip
    of its hull, and the edge-slide check follows the material point on the screw's axis, which a
    roll carries away and back (by about 28 mm over the bottle's shoulder); and an object lowered
    onto a side can fall the last part of the way under its own weight, ahead of the hand (the
    bottle grasped lower, in a trial before its grasp was raised: 21 mm in the grasp).
    """
    i = res.index
    data = ctrl.data
    X_true = scene.object_pose(data, i)
    frame = np.eye(4)  # relabels the planner's body frame as the object's own (judging only)
    if eyes is None:
        # Plan from rest: a bottle planned on its landing pose rolls away from it before the
        # fingers close, and closing them rolls it back only in part (see docs/history.md,
        # Planning from rest). With perception the caller has waited before looking.
        _wait_for_rest(scene, ctrl, [i])
        X_true = scene.object_pose(data, i)
    t0 = time.perf_counter()
    spec, X_WO = scene.objects[i], X_true
    if eyes is not None:
        b = eyes.last[i]
        assert b is not None  # _attempt labels an object not seen
        spec, X_WO = b.spec, b.X_WO
        frame = body_frame_to_true(spec, X_WO, X_true)
        checker = CollisionChecker(scene, data, believed=_believed(scene, data, eyes.last))
    else:
        if pose_noise is not None:  # the planner is given a noisy pose (a randomisation factor)
            X_WO = pose_noise(X_WO)
        checker = CollisionChecker(scene, data)
    try:
        with spans("plan_pivot_s"):
            plan = plan_pivot(
                spec,
                X_WO,
                i,
                ik,
                scene.arm_q(data) if eyes is None else eyes.q_work,
                scene.table_z,
                mode=mode,
                edge=edge,
                timing=timing,
                checker=checker,
                up_axes_W=up_axes_W,
            )
    finally:
        res.plan_s += time.perf_counter() - t0
    res.plan, res.edge, res.theta_deg = plan, plan.screw.edge_index, np.degrees(plan.screw.theta)
    res.X_WO_goal = plan.X_WO_goal @ frame
    res.grasps_tried += plan.grasps_tried
    t1 = time.perf_counter()
    t_cycle = data.time  # planning takes no simulated time: the cycle starts with the approach
    if eyes is not None:
        eyes.fresh = False  # the arm moves
    try:
        res.plan_s += _approach(scene, ctrl, plan.q_pregrasp, seed, spans)
    except PlanningFailure:
        res.plan_s += time.perf_counter() - t1  # planning alone: nothing was executed
        raise
    ctrl.follow(dense_trajectory(plan.descent, plan.descent_duration, ctrl.dt))
    ctrl.gripper(close=True)
    X_OG_closed = np.linalg.inv(scene.object_pose(data, i)) @ scene.tcp_pose(data)
    res.pivot_trace = ctrl.follow(plan.pivot_trajectory(ctrl.dt), watch=i)
    res.pivots += 1
    with spans("judge_s"):
        _, X_WG, X_WO_trace = res.pivot_trace.arrays()
        failure, detail, stats = judge_pivot(
            plan, X_WG, X_WO_trace, X_OG_closed, X_WO_start=None if eyes is None else X_true
        )
        _add_pivot_stats(res.extras, {**stats, **_hand_clearance(plan, scene.table_z)})
    ctrl.gripper(close=False)
    ctrl.follow(dense_trajectory(plan.retreat, plan.retreat_duration, ctrl.dt))
    res.cycle_s = (res.cycle_s or 0.0) + float(data.time - t_cycle)
    if failure and up_axes_W is None:
        res.failure, res.detail = failure, detail
    elif failure:  # not a failure of the plan, but kept in words with the row
        res.detail = f"pivot {res.pivots} of its plan would have been {failure}: {detail}"


def _follows_graph(obj: ObjectSpec, res: ObjectResult) -> bool:
    """Whether the object's pivots follow its pivot graph (:func:`_next_pivot`): a YCB scan's
    always; another object's where it was put on a resting pose from which its plan has more
    than one pivot (the bottle standing on its cap rolls over its shoulder onto a side first).
    Every other object takes the one pivot that brings an upright axis vertical: the path of
    every study with ``--initial lying``, which the graph would change only by a second pivot
    after a first that left the object lying."""
    planned = res.extras.get("planned_pivots")
    return obj.kind in YCB_KINDS or (planned is not None and planned > 1)


#: The most pivots of one object's plan through its pivot graph.
MAX_PIVOTS = 3
#: :func:`_next_pivot`'s answer when the object is upright.
_UPRIGHT = np.zeros(3)


def _next_pivot(scene: Scene, data: Any, res: ObjectResult, step: int) -> np.ndarray | None:
    """What the next pivot of object ``res.index`` brings vertical: None, one of its upright axes
    (the last pivot of its plan, the only one but for a YCB scan); else, for a YCB scan whose plan
    through its pivot graph (:mod:`reorient.geometry.stable`) from where it rests now has more
    pivots, the inward normal of the first pivot's target face in world (squared to the planning
    box's edges), (1, 3); ``_UPRIGHT`` if a pivot already stood it up.

    Raises:
        PlanningFailure: ``no_edge`` if a pivot left it on a face from which no graspable pivots
            lead upright.
    """
    obj = scene.objects[res.index]
    if not _follows_graph(obj, res):
        return _UPRIGHT if step else None
    shape = mesh_object(obj)
    X = scene.object_pose(data, res.index)
    R = X[:3, :3]
    pose = shape.resting_pose(R)
    plan = shape.graph.plan(pose.index)
    if plan is None:
        raise PlanningFailure(
            "no_edge",
            f"after {res.pivots} pivot(s) it rests on pose {pose.index}, from which no graspable "
            "pivots lead upright",
        )
    if not plan:
        return _UPRIGHT if step else None  # tilted within its upright face: the planner's call
    if len(plan) == 1:
        return None
    # The target face's inward normal, made perpendicular to the planning box's axis nearest in
    # direction to the graph's pivot axis: the box's edges are the planner's pivot axes, and a
    # pivot about one of them then brings it exactly vertical. The face itself may end a few
    # degrees off (a can's hull facets turn by 20 deg about its axis, and one of them is rarely
    # square to the box): the object settles onto it, and the next pivot is planned from there.
    up = -(R @ shape.graph.poses[plan[0].target].normal_O)
    axes = object_box(obj, X).R_WB
    u = axes[:, int(np.argmax(np.abs(axes.T @ (R @ plan[0].axis_O))))]
    up -= (up @ u) * u
    return (up / np.linalg.norm(up))[None]


def run_scene(
    placed: Sequence[PlacedObject],
    mode: str = "rigid",
    ik: PandaIK | None = None,
    seed: int = 0,
    edges: Sequence[int | None] | None = None,
    timing: str = "quintic",
    rrd_path: str | Path | None = None,
    video_path: str | Path | None = None,
    callbacks: list | None = None,
    progress: ProgressBar | None = None,
    physics: Physics | None = None,
    pose_noise: PoseNoise | None = None,
    perception: PerceptionConfig | None = None,
) -> SceneResult:
    """Build, settle and run one scene; every object gets a judged :class:`ObjectResult`.

    Args:
        placed: The objects and their initial poses.
        mode: Grasp model, ``"rigid"`` or ``"slip"``.
        ik: A reusable IK solver (built if None; building compiles the robot model).
        seed: Seeds the approach planner (object ``i`` uses ``seed * 100 + i``).
        edges: Per object, the OBB edge to pivot about, or None for the default choice.
        timing: Time scaling of the pivot: linear, cubic or quintic.
        rrd_path: Write a Rerun recording of the rollout there (``.rrd``), or None.
        video_path: Render an MP4 of the rollout there (offscreen), or None.
        callbacks: Extra per-step callbacks, called with the ``MjData`` after each step.
        progress: A progress bar to draw while the rollout runs, or None.
        physics: The scene's physical parameters (:class:`reorient.sim.physics.Physics`; None:
            nominal). Its ``size_scale`` has acted already, on ``placed``.
        pose_noise: Noise on each object pose the planner reads, or None (the true poses);
            with depth perception the camera's noise stands in for it (it is not applied).
        perception: Where the planner's poses come from (None: the simulator's); with
            ``source="depth"`` the closed loop of the module docstring.
    """
    if mode not in PIVOT_MODES:
        raise ValueError(f"Unknown mode {mode!r}; valid modes: {PIVOT_MODES}")
    wall0 = time.perf_counter()
    spans = Spans()
    perception = perception or PerceptionConfig()
    perception.check_kinds([p.spec.kind for p in placed])
    with spans("build_s"):
        ik = ik or PandaIK()
        scene = build_scene(
            [p.spec for p in placed], [p.X_WO for p in placed], slip=mode == "slip",
            physics=physics,
        )  # fmt: skip
        data = scene.make_data()
    with spans("settle_s"):
        settle(scene, data)
    cbs = list(callbacks or []) + ([progress] if progress is not None else [])
    recorder: RolloutRecorder | None = None
    video: VideoRecorder | None = None
    if rrd_path is not None:
        with spans("record_s"):
            recorder = RolloutRecorder(
                scene, rrd_path, every=10, perception=perception.uses_cameras
            )
            recorder.log_static_scene()
        fingers = [scene.model.joint(n).qposadr[0] for n in FINGER_JOINTS]

        def log_step(d: Any) -> None:
            if recorder.log_state(d):
                recorder.log_scalars({"gripper/opening_m": float(d.qpos[fingers].sum())})

        cbs.append(log_step)
    if video_path is not None:
        with spans("record_s"):
            video = VideoRecorder(scene, video_path)
        cbs.append(video)
    ctrl = Controller(scene, data, cbs)
    eyes: _Eyes | None = None
    if perception.uses_cameras:
        with spans("perceive_s"):
            perceiver = Perceiver(
                scene, perception, np.random.default_rng([seed, 5]), cameras=("overhead",)
            )
        eyes = _Eyes(perceiver, seed * 100 + 98, recorder)
    # Everything at rest before the first move, so that an object rolling onto its resting side
    # is not taken for one disturbed by the first object's handling.
    _wait_for_rest(scene, ctrl, range(len(placed)))
    edges = list(edges) if edges is not None else [None] * len(placed)
    results = [
        ObjectResult(
            i,
            p.spec.kind,
            p.spec.label(),
            mode,
            scene.object_pose(data, i),
            perception=perception.source,
        )
        for i, p in enumerate(placed)
    ]
    for res in results:
        resting = placed[res.index].resting
        res.extras.update(initial_pose_stats(scene.objects[res.index], res.X_WO_initial, resting))
        if res.extras["initial_tilt_deg"] <= UPRIGHT_TOL_DEG:
            res.failure, res.detail = "already_upright", "upright before anything moved"
        elif "initial_pose_index" in res.extras and res.extras["planned_pivots"] is None:
            res.failure = "unreachable"
            pose, p = res.extras["initial_pose_index"], res.extras["initial_pose_probability"]
            res.detail = f"no graspable pivots to upright from resting pose {pose} (p = {p:.3f})"
    poses = None
    if eyes is not None:
        poses = [None if b is None else (b.spec, b.X_WO) for b in _look(scene, ctrl, eyes, spans)]
    order = handling_order(scene, data, edges, poses)
    # The poses of all objects (with perception: the beliefs) when each was last planned.
    seen: dict[int, list[Any]] = {}
    for attempt in range(1 + RETRY_ROUNDS):
        if attempt == 0:
            todo = [i for i in order if results[i].failure not in EXCLUDED_LABELS]
            if progress is not None:
                progress.start(len(todo), float(data.time))
        else:  # standing up a neighbour can free a grasp or a path: plan the failures again
            if eyes is not None:
                _look(scene, ctrl, eyes, spans)
            todo = [
                i for i in order if i in seen and _retry(scene, data, results[i], seen[i], eyes)
            ]
            if progress is not None:
                progress.add_objects(len(todo))
        for i in todo:
            res = results[i]
            before = [scene.object_pose(data, k) for k in range(len(results))]
            _attempt(
                scene, ctrl, ik, res, mode, edges[i], timing, seed, attempt, spans, recorder,
                pose_noise, eyes,
            )  # fmt: skip
            seen[i] = before if eyes is None else res.seen
            if progress is not None:
                progress.object_done()
            for k, X in enumerate(before):  # those that had passed their own check, moved by it
                if k != i and _moved_after_success(scene, data, results[k], X):
                    results[k].disturbed_by = i
    before = [scene.object_pose(data, k) for k in range(len(results))]
    with contextlib.suppress(PlanningFailure):  # staying put is fine: judged where they are
        _approach(scene, ctrl, HOME_Q, seed * 100 + 99, spans)
    ctrl.hold(FINAL_HOLD)
    for k, X in enumerate(before):  # moved by the way home: attributed to it (index -1)
        if _moved_after_success(scene, data, results[k], X):
            results[k].disturbed_by = HOME_MOVE
    with spans("record_s"):
        for closer in (recorder, video, progress):
            if closer is not None:
                closer.close()
    if eyes is not None:
        with spans("perceive_s"):
            eyes.perceiver.close()
    with spans("judge_s"):
        _judge_all(scene, data, results)
    wall = time.perf_counter() - wall0
    timings = spans.seconds
    timings["mj_step_s"], timings["callbacks_s"] = ctrl.step_s, ctrl.callback_s
    timings["other_s"] = wall - sum(v for k, v in timings.items() if k != "other_s")
    return SceneResult(scene, results, wall, float(data.time), timings, ctrl.steps)


def _moved_after_success(scene: Scene, data: Any, res: ObjectResult, X_before: np.ndarray) -> bool:
    """Whether an object that had passed its own check (``interim_success``) and had not been
    moved since has moved from ``X_before`` (:func:`disturbed`). Only such an object is
    ``disturbed``: one moved before its own turn is planned from where it lies, and one moved
    after its own pivot had failed keeps its own label."""
    if not res.interim_success or res.disturbed_by is not None:
        return False
    return disturbed(scene.objects[res.index], X_before, scene.object_pose(data, res.index),
                     scene.table_z)  # fmt: skip


def _retry(
    scene: Scene, data: Any, res: ObjectResult, seen: Sequence[Any], eyes: _Eyes | None = None
) -> bool:
    """Whether an object is planned again: its last attempt failed in planning (``ik``,
    ``plan``) or perception, so nothing was executed, and another object has moved since
    (:func:`disturbed`: stood up, pushed; with perception, as the robot sees it:
    :func:`_perceived_moved` between ``seen``, the beliefs of its last attempt, and the latest
    look), which may have freed its grasp, path or view; planning an unchanged scene again would
    repeat the same failure."""
    if res.failure not in RETRY_FAILURES or res.pivot_trace is not None:
        return False
    if eyes is not None:
        return any(_perceived_moved(b, eyes.last[k]) for k, b in enumerate(seen) if k != res.index)
    return any(
        disturbed(scene.objects[k], X, scene.object_pose(data, k), scene.table_z)
        for k, X in enumerate(seen)
        if k != res.index
    )


def _attempt(
    scene: Scene,
    ctrl: Controller,
    ik: PandaIK,
    res: ObjectResult,
    mode: str,
    edge: int | None,
    timing: str,
    seed: int,
    attempt: int,
    spans: Spans,
    recorder: RolloutRecorder | None,
    pose_noise: PoseNoise | None = None,
    eyes: _Eyes | None = None,
) -> None:
    """One attempt at object ``res.index``: plan, execute and check it; a failure is labelled in
    ``res``, never raised (except the caller's own bad ``edge``)."""
    i, data = res.index, ctrl.data
    res.attempts += 1
    res.plan_s = 0.0
    res.failure, res.detail, res.plan = "", "", None
    res.belief, res.perceived_success = None, None
    t_sim, t_wall = data.time, time.perf_counter()
    try:
        if recorder is not None:
            with spans("record_s"):
                recorder.log_plan_inputs(data, i)
        if eyes is not None:
            waited = _wait_for_rest(scene, ctrl, [i])  # plan from rest (see _reorient_one)
            # The last look still shows the scene if the arm has not moved since and the object
            # was at rest at once (the shortest wait); else look again.
            if not (eyes.fresh and waited <= PLAN_REST_WINDOW + REST_STEP):
                _look(scene, ctrl, eyes, spans)
            res.seen = list(eyes.last)
            b = res.seen[i]
            res.belief = b
            if b is None:
                raise PlanningFailure(
                    "perception",
                    "not seen by the overhead camera (occluded by a neighbour, a sliver seen "
                    "edge-on, off the image)",
                )
            res.est_errors = belief_errors(
                scene.objects[i], scene.object_pose(data, i), b, scene.table_z
            )
        X_now = scene.object_pose(data, i)
        tilt_now = tilt_deg(scene.objects[i], X_now)
        upright = tilt_now <= UPRIGHT_TOL_DEG
        if res.belief is not None:
            upright = perceived_tilt_ok(res.belief, UPRIGHT_TOL_DEG)
        if upright:  # stood up by another's pivot
            res.X_WO_goal = X_now
            if tilt_now > UPRIGHT_TOL_DEG:
                res.failure = "perception"
                res.detail = f"seen upright, but tilted {tilt_now:.0f} deg: not handled"
        else:
            rrt_seed = seed * 100 + i + 30 * attempt
            for step in range(MAX_PIVOTS):
                if step:  # the next pivot of a longer plan, from where the last one left it
                    ctrl.hold(OBJECT_HOLD)
                    _wait_for_rest(scene, ctrl, [i])
                ups = _next_pivot(scene, data, res, step)
                if ups is _UPRIGHT:
                    break
                _reorient_one(
                    scene, ctrl, ik, res, mode, edge, timing, rrt_seed + 1000 * step, spans,
                    pose_noise, eyes, up_axes_W=ups,
                )  # fmt: skip
                if res.failure or ups is None:
                    break
            ctrl.hold(OBJECT_HOLD)
            assert res.plan is not None and res.X_WO_goal is not None  # set with the plan
            with spans("judge_s"):
                interim = judge(scene, data, i, res.X_WO_goal, res.X_WO_initial)
            res.interim_success = interim.success
            if eyes is not None:  # the robot's own check, on what it sees
                after = _look(scene, ctrl, eyes, spans)[i]
                res.perceived_success = perceived_success(
                    after, res.plan.X_WO_goal, UPRIGHT_TOL_DEG, GOAL_DISTANCE
                )
    except PlanningFailure as err:
        res.failure, res.detail = err.reason, err.detail
        res.grasps_tried += err.grasps_tried
        if err.screw is not None:
            res.edge, res.theta_deg = err.screw.edge_index, np.degrees(err.screw.theta)
    except ValueError:
        if edge is not None:
            raise  # the caller's edge for this object is out of range or not admissible
        res.failure = "error"
        res.detail = traceback.format_exc(limit=3)
    except Exception as err:  # one trial must not end an evaluation of hundreds
        res.failure = "error"
        res.detail = f"{type(err).__name__}: {err} | {traceback.format_exc(limit=3)}"
    res.sim_s += data.time - t_sim
    res.wall_s += time.perf_counter() - t_wall
    if recorder is not None and res.plan is not None:
        with spans("record_s"):
            recorder.log_plan_result(res.plan, res.pivot_trace)


def handling_order(
    scene: Scene,
    data: Any,
    edges: Sequence[int | None] | None = None,
    poses: Sequence[tuple[ObjectSpec, np.ndarray] | None] | None = None,
) -> list[int]:
    """The order to handle the objects in: an object whose goal would block another's grasp
    goes after it.

    For each object the default pivot (or ``edges[i]``) gives its goal pose and its grasp point;
    object ``i`` blocks object ``j`` when ``i``'s upright footprint at its goal comes within
    ``CLEARANCE`` of the square ``GRASP_REACH`` around ``j``'s grasp point (the open fingers and
    the pads). Blocked objects go first; the rest keep their scene order (a cycle, too).
    ``poses`` gives each object's spec and pose as perceived (None: not seen, no constraint);
    without it the true ones are used.
    """
    n = len(scene.objects)
    edges = list(edges) if edges is not None else [None] * n
    goals: list[np.ndarray | None] = [None] * n
    grips: list[np.ndarray | None] = [None] * n
    for i in range(n):
        if poses is None:
            obj, X = scene.objects[i], scene.object_pose(data, i)
        elif (seen := poses[i]) is None:
            continue
        else:
            obj, X = seen
        box = object_box(obj, X)
        try:
            screw = choose_pivot_edge(box, obj.upright_axes_W(X), scene.table_z, edge=edges[i])
            # the first grasp only: straight down (the first pitch), closing along +u
            first = grasp_candidates(box, screw, X, scene.table_z, pitches=GRASP_PITCHES[:1])[0]
            g = first.X_WG[:2, 3]
        except ValueError:  # no admissible edge or grasp, already upright: no constraint
            continue
        goals[i] = footprint(obj, screw.displacement(1.0) @ X)
        grips[i] = rectangle((g[0] - GRASP_REACH, g[0] + GRASP_REACH),
                             (g[1] - GRASP_REACH, g[1] + GRASP_REACH))  # fmt: skip
    after: dict[int, set[int]] = {i: set() for i in range(n)}  # i must wait for these
    for i in range(n):
        for j in range(n):
            goal, grip = goals[i], grips[j]
            if (
                i != j
                and goal is not None
                and grip is not None
                and polygon_gap(goal, grip) < CLEARANCE
            ):
                after[i].add(j)
    order: list[int] = []
    while len(order) < n:
        ready = [i for i in range(n) if i not in order and after[i] <= set(order)]
        order.append(ready[0] if ready else min(set(range(n)) - set(order)))
    return order


def _judge_all(scene: Scene, data: Any, results: Sequence[ObjectResult]) -> None:
    """The final judgement of every object, at the end of the scene."""
    for res in results:
        X_plan = res.X_WO_goal if res.X_WO_goal is not None else res.X_WO_initial
        if res.failure in EXCLUDED_LABELS:  # not tried
            res.metrics = judge(scene, data, res.index, X_plan, res.X_WO_initial, res.failure)
            continue
        final = judge(scene, data, res.index, X_plan, res.X_WO_initial)
        if not final.success:
            # The final state decides success; the label says why it failed: moved by another
            # object's handling (or the arm's way home) after it had passed its own check, else
            # what went wrong while planning or executing it, else what is wrong with the final
            # state (one that passed its own check and was not moved: its own motion since).
            label = "disturbed" if res.disturbed_by is not None else res.failure
            if label:
                final = judge(scene, data, res.index, X_plan, res.X_WO_initial, label)
        res.metrics = final
