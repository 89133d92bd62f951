"""One object's attempt: look (with perception), plan, approach, descend, close, pivot (once,
or pivot by pivot through its pivot graph), open, retreat, and its own check; every failure a
label in its :class:`~reorient.rollout.results.ObjectResult`, never an exception."""

from __future__ import annotations

import dataclasses
import time
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from reorient.geometry.footprint import footprint, polygon_gap
from reorient.geometry.objects import UPRIGHT_TOL_DEG, ObjectSpec, lowest_point_height
from reorient.perception.perceive import (
    belief_errors,
    body_frame_to_true,
    perceived_success,
    perceived_tilt_ok,
)
from reorient.planning.critic import Critic
from reorient.planning.ik import PandaIK
from reorient.planning.limits import resample, validate
from reorient.planning.motion import CollisionChecker, JointTrajectory
from reorient.planning.pivot import (
    Candidate,
    PivotPlan,
    PlanningFailure,
    dense_trajectory,
    plan_pivot,
)
from reorient.rollout.controller import Controller
from reorient.rollout.judge import (
    GOAL_DISTANCE,
    PLAN_REST_WINDOW,
    TABLE_TOL_M,
    goal_face_up_O,
    judge,
    judge_pivot,
    on_tallest_face,
    tilt_deg,
)
from reorient.rollout.look import Eyes, believed, look, needs_second_look, second_look
from reorient.rollout.moves import REST_STEP, approach, wait_for_rest
from reorient.rollout.multipivot import MAX_PIVOTS, UPRIGHT, next_pivot
from reorient.rollout.recording import RolloutRecorder
from reorient.rollout.results import Considered, ObjectResult, Spans, lying_stats
from reorient.sim.clearance import CLEARANCE_EVERY
from reorient.sim.physics import PoseNoise
from reorient.sim.scene import Scene

#: Hold after each retreat before the interim check [s] (the object has come to rest by then in
#: the slip and rigid rollouts alike; the next object's plan waits for rest anyway).
OBJECT_HOLD = 0.5


def planner_poses(run: Rollout) -> list[tuple[ObjectSpec, np.ndarray] | None]:
    """Each object as the planner knows it: its spec and the simulator's pose, or with
    perception the last look's belief (None: not seen)."""
    scene, data = run.scene, run.ctrl.data
    if run.eyes is None:
        return [(scene.objects[k], scene.object_pose(data, k)) for k in range(len(scene.objects))]
    return [None if b is None else (b.spec, b.X_WO) for b in run.eyes.last]


def planner_world(run: Rollout) -> dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]]:
    """The collision checker's objects as the planner knows them (:func:`believed` with
    perception; empty, the simulator's poses, without)."""
    if run.eyes is None:
        return {}
    return believed(run.scene, run.ctrl.data, run.eyes.last)


def hand_clearance(plan: PivotPlan, table_z: float) -> dict[str, float]:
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
PIVOT_COMBINE = {
    "grasp_drift_m": np.fmax,
    "grasp_turn_deg": np.fmax,
    "edge_slide_m": np.fmax,
    "min_tcp_height_m": np.fmin,
    "manipulability_min": np.fmin,
    "hand_clearance_m": np.fmin,
    "wrist_rotation_deg": np.add,
    "joint_travel_deg": np.add,
}


def add_pivot_stats(extras: dict[str, Any], stats: dict[str, float]) -> None:
    """Fold one executed pivot's path keys into an object's ``extras`` (:data:`PIVOT_COMBINE`),
    each pivot's drift kept in ``pivot_drift_m``."""
    first = "pivot_drift_m" not in extras
    for key, value in stats.items():
        combine = PIVOT_COMBINE.get(key)
        extras[key] = value if first or combine is None else float(combine(extras[key], value))
    extras["pivot_drift_m"] = [*extras.get("pivot_drift_m", []), stats["grasp_drift_m"]]


@dataclass
class Rollout:
    """What every step of one scene's rollout shares, handed to each step as one argument.

    Attributes:
        scene: The scene.
        ctrl: Its controller (and through it the ``MjData``).
        ik: The planner's IK solver.
        mode: Grasp model, ``"rigid"`` or ``"slip"``.
        timing: Time scaling of the pivots.
        seed: The scene's seed (the approaches' RRT seeds derive from it).
        spans: The wall-time spans of the scene.
        recorder: The Rerun recording, or None.
        pose_noise: Noise on the poses the planner reads, or None.
        eyes: Depth perception, or None (the planner reads the simulator's poses).
        critic: A learned critic ordering each plan's candidates
            (:mod:`reorient.planning.critic`), or None (the planner's fixed order).
    """

    scene: Scene
    ctrl: Controller
    ik: PandaIK
    mode: str
    timing: str
    seed: int
    spans: Spans
    recorder: RolloutRecorder | None = None
    pose_noise: PoseNoise | None = None
    eyes: Eyes | None = None
    critic: Critic | None = None


def plan_context(run: Rollout, i: int, spec: ObjectSpec, X_WO: np.ndarray) -> dict[str, Any]:
    """What a critic is told of object ``i`` as it is planned from ``X_WO`` (``spec``: the
    model the planner holds): the grasp model, its box and nominal mass, where and how it lies
    (:func:`lying_stats`) and its gap to the nearest other object's outline where the planner
    knows them (with perception: where they are seen)."""
    scene, data = run.scene, run.ctrl.data
    others = []
    for j in range(len(scene.objects)):
        if j == i:
            continue
        seen = None if run.eyes is None else run.eyes.last[j]
        if run.eyes is None:
            others.append(footprint(scene.objects[j], scene.object_pose(data, j)))
        elif seen is not None:
            others.append(footprint(seen.spec, seen.X_WO))
    mine = footprint(spec, X_WO)
    size = spec.extents
    return {
        "mode": run.mode, "size_x_m": size[0], "size_y_m": size[1], "size_z_m": size[2],
        "mass_kg": spec.mass, **lying_stats(spec, X_WO),
        "initial_gap_m": min((polygon_gap(mine, o) for o in others), default=None),
    }  # fmt: skip


def _planned(
    run: Rollout, res: ObjectResult, edge: int | None, up_axes_W: np.ndarray | None
) -> tuple[PivotPlan, np.ndarray, np.ndarray]:
    """The pivot's plan from where object ``res.index`` lies (with perception: where it is seen),
    the planning wall time added to ``res.plan_s``; returns the plan, the true pose it was
    planned at and the frame that relabels the planner's body frame as the object's own (for
    judging only)."""
    scene, data, i, eyes = run.scene, run.ctrl.data, res.index, run.eyes
    X_true = scene.object_pose(data, i)
    frame = np.eye(4)
    if eyes is None:
        # Plan from rest: a bottle planned on its landing pose rolls away from it before the
        # fingers close, and closing them rolls it back only in part (see docs/history.md,
        # Planning from rest). With perception the caller has waited before looking.
        wait_for_rest(scene, run.ctrl, [i])
        X_true = scene.object_pose(data, i)
    t0 = time.perf_counter()
    spec, X_WO = scene.objects[i], X_true
    if eyes is not None:
        b = eyes.last[i]
        assert b is not None  # attempt_object labels an object not seen
        spec, X_WO = b.spec, b.X_WO
        frame = body_frame_to_true(spec, X_WO, X_true)
        checker = CollisionChecker(scene, data, believed=believed(scene, data, eyes.last))
    else:
        if run.pose_noise is not None:  # the planner is given a noisy pose (a randomisation)
            X_WO = run.pose_noise(X_WO)
        checker = CollisionChecker(scene, data)
    log: list[Candidate] = []
    ranker = None if run.critic is None else run.critic.ranker(plan_context(run, i, spec, X_WO))
    try:
        with run.spans("plan_pivot_s"):
            plan = plan_pivot(
                spec, X_WO, i, run.ik, scene.arm_q(data) if eyes is None else eyes.q_work,
                scene.table_z, mode=run.mode, edge=edge, timing=run.timing, checker=checker,
                up_axes_W=up_axes_W, candidates=log, ranker=ranker,
            )  # fmt: skip
    finally:
        res.plan_s += time.perf_counter() - t0
        res.candidates.extend(Considered(res.attempts, res.pivots, c) for c in log)
    return plan, X_true, frame


def _executed(res: ObjectResult) -> None:
    """Mark the chosen grasp of the plan just executed (the last chosen one considered)."""
    for k in range(len(res.candidates) - 1, -1, -1):
        if res.candidates[k].candidate.chosen:
            res.candidates[k] = dataclasses.replace(res.candidates[k], executed=True)
            return


#: Every how many 1 kHz samples of an executed motion its torques are computed (the inverse
#: dynamics is the check's cost; its other limits are checked at every sample).
LIMIT_TORQUE_EVERY = 10


def check_limits(run: Rollout, res: ObjectResult, name: str, traj: JointTrajectory) -> None:
    """Check a motion the object's handling executes against the Panda's published limits, its
    command stream resampled at 1 kHz (:func:`reorient.planning.limits.validate`), and keep the
    object's worst ratio (``res.limit_ratio``, ``res.limit_worst`` naming the limit and motion)."""
    with run.spans("judge_s"):
        q = resample(traj.t, traj.q, traj.qd)
        report = validate(
            q, run.scene.model, run.scene.arm_dof_adr, torque_every=LIMIT_TORQUE_EVERY
        )
    ratio = max(report.ratios.values())
    if res.limit_ratio is None or ratio > res.limit_ratio:
        res.limit_ratio, res.limit_worst = ratio, f"{report.worst} ({name})"


def checked(run: Rollout, res: ObjectResult, name: str, traj: JointTrajectory) -> JointTrajectory:
    """``traj``, after :func:`check_limits`."""
    check_limits(run, res, name, traj)
    return traj


def reorient_one(
    run: Rollout,
    res: ObjectResult,
    edge: int | None,
    seed: int,
    up_axes_W: np.ndarray | None = None,
) -> None:
    """Plan and execute one pivot of object ``res.index``: to upright, or with ``up_axes_W`` to
    bring one of those world directions vertical (a pivot of a longer plan); ``seed`` seeds its
    approach.

    A pivot of a longer plan is judged by where it leaves the object, since the next pivot is
    planned from there (:func:`next_pivot`: a pose from which no plan leads upright is
    ``no_edge``): its grasp may drift or its edge slide without a ``slip`` or ``edge_slide``
    label (the row's ``detail`` says so). Such a pivot often rolls the object over a rounded strip
    of its hull, and the edge-slide check follows the material point on the screw's axis, which a
    roll carries away and back (by about 28 mm over the bottle's shoulder); and an object lowered
    onto a side can fall the last part of the way under its own weight, ahead of the hand (the
    bottle grasped lower, in a trial before its grasp was raised: 21 mm in the grasp).
    """
    scene, ctrl, i = run.scene, run.ctrl, res.index
    data = ctrl.data
    plan, X_true, frame = _planned(run, res, edge, up_axes_W)
    res.plan, res.edge, res.theta_deg = plan, plan.screw.edge_index, np.degrees(plan.screw.theta)
    res.X_WO_goal = plan.X_WO_goal @ frame
    if res.unknown:  # judged on the true object's face that the hull's goal puts down
        res.goal_up_O = goal_face_up_O(scene.objects[i], res.X_WO_goal)
    res.grasps_tried += plan.grasps_tried
    t1 = time.perf_counter()
    t_cycle = data.time  # planning takes no simulated time: the cycle starts with the approach
    if run.eyes is not None:
        run.eyes.fresh = False  # the arm moves
    # The fingers open only as wide as the grasp needs, for the approach (checked at the
    # commanded opening) and the descent (checked at the plan's).
    ctrl.gripper(close=False, opening=plan.opening)
    try:
        res.plan_s += approach(
            scene,
            ctrl,
            plan.q_pregrasp,
            seed,
            run.spans,
            lambda n, tr: check_limits(run, res, n, tr),
        )
    except PlanningFailure:
        res.plan_s += time.perf_counter() - t1  # planning alone: nothing was executed
        raise
    ctrl.follow(
        checked(run, res, "descent", dense_trajectory(plan.descent, plan.descent_duration, ctrl.dt))
    )
    ctrl.gripper(close=True)
    X_OG_closed = np.linalg.inv(scene.object_pose(data, i)) @ scene.tcp_pose(data)
    res.pivot_trace = ctrl.follow(
        checked(run, res, "pivot", plan.pivot_trajectory(ctrl.dt)), watch=i
    )
    _executed(res)
    res.pivots += 1
    with run.spans("judge_s"):
        _, X_WG, X_WO_trace = res.pivot_trace.arrays()
        failure, detail, stats = judge_pivot(
            plan, X_WG, X_WO_trace, X_OG_closed, X_WO_start=None if run.eyes is None else X_true
        )
        add_pivot_stats(res.extras, {**stats, **hand_clearance(plan, scene.table_z)})
    ctrl.gripper(close=False, opening=plan.opening)
    ctrl.follow(
        checked(run, res, "retreat", dense_trajectory(plan.retreat, plan.retreat_duration, ctrl.dt))
    )
    res.cycle_s = (res.cycle_s or 0.0) + float(data.time - t_cycle)
    if failure and up_axes_W is None:
        res.failure, res.detail = failure, detail
    elif failure:  # not a failure of the plan, but kept in words with the row
        res.detail = f"pivot {res.pivots} of its plan would have been {failure}: {detail}"


def _seen(run: Rollout, res: ObjectResult) -> None:
    """With perception, the belief object ``res.index`` is planned from: after it is at rest,
    the last look if it still shows the scene, else a new one, and where its pivot needs more
    than that look can tell (:func:`needs_second_look`) a second look with the wrist camera;
    raises ``perception`` if the object is not seen."""
    eyes, i = run.eyes, res.index
    assert eyes is not None
    waited = wait_for_rest(run.scene, run.ctrl, [i])  # plan from rest (see reorient_one)
    # The last look still shows the scene if the arm has not moved since and the object was at
    # rest at once (the shortest wait); else look again.
    if not (eyes.fresh and waited <= PLAN_REST_WINDOW + REST_STEP):
        look(run.scene, run.ctrl, eyes, run.spans)
    b = eyes.last[i]
    res.seen, res.belief = list(eyes.last), b
    if b is None:
        raise PlanningFailure(
            "perception",
            "not seen by the overhead camera (occluded by a neighbour, a sliver seen edge-on, off "
            "the image)",
        )
    if needs_second_look(b):  # eyes.last keeps the fused belief where the wrist camera saw it
        b = second_look(run.scene, run.ctrl, eyes, run.ik, i, run.spans) or b
        res.seen, res.belief = list(eyes.last), b
    data = run.ctrl.data
    res.est_errors = belief_errors(
        run.scene.objects[i], run.scene.object_pose(data, i), b, run.scene.table_z
    )


def _pivots(run: Rollout, res: ObjectResult, edge: int | None, rrt_seed: int) -> None:
    """Its pivots (one, or pivot by pivot through its pivot graph, each planned from where the
    last one left it: with perception, from a look after it), then its own check after a hold
    (and with perception, the robot's own check on what it sees)."""
    scene, ctrl, i = run.scene, run.ctrl, res.index
    for step in range(MAX_PIVOTS):
        if step:  # the next pivot of a longer plan, from where the last one left it
            ctrl.hold(OBJECT_HOLD)
            if run.eyes is None:
                wait_for_rest(scene, ctrl, [i])
            else:
                _seen(run, res)
        obj, X = scene.objects[i], scene.object_pose(ctrl.data, i)
        if res.belief is not None:
            obj, X = res.belief.spec, res.belief.X_WO
        try:
            ups = next_pivot(obj, X, res.pivots, step)
        except PlanningFailure as err:
            if run.eyes is None or step:
                raise
            # The true pose has a plan (else the object is labelled unreachable, untried).
            raise PlanningFailure("perception", f"believed unreachable: {err.detail}") from None
        if ups is UPRIGHT:
            break
        reorient_one(run, res, edge, rrt_seed + 1000 * step, up_axes_W=ups)
        if res.failure or ups is None:
            break
    ctrl.hold(OBJECT_HOLD)
    assert res.plan is not None and res.X_WO_goal is not None  # set with the plan
    with run.spans("judge_s"):
        interim = judge(scene, ctrl.data, i, res.X_WO_goal, res.X_WO_initial, up_O=res.goal_up_O)
    res.interim_success = interim.success
    if run.eyes is not None:  # the robot's own check, on what it sees
        after = look(scene, ctrl, run.eyes, run.spans)[i]
        res.perceived_success = perceived_success(
            after, res.plan.X_WO_goal, UPRIGHT_TOL_DEG, GOAL_DISTANCE
        )


def _attempted(run: Rollout, res: ObjectResult, edge: int | None, attempt: int) -> None:
    """The body of :func:`attempt_object`, raising what it labels."""
    scene, i = run.scene, res.index
    if run.recorder is not None:
        with run.spans("record_s"):
            run.recorder.log_plan_inputs(run.ctrl.data, i)
    X_now = scene.object_pose(run.ctrl.data, i)
    drop = lowest_point_height(scene.objects[i], X_now, scene.table_z)
    if drop < -TABLE_TOL_M:  # off the table before its turn: nothing to plan on
        raise PlanningFailure(
            "not_on_table",
            f"off the table before its turn (its lowest point {-drop:.3f} m below the table top): "
            "moved by the scene's settling or another object's handling",
        )
    if run.eyes is not None:
        _seen(run, res)
    tilt_now = tilt_deg(scene.objects[i], X_now)
    upright = tilt_now <= UPRIGHT_TOL_DEG
    if res.belief is not None:
        upright = perceived_tilt_ok(res.belief, UPRIGHT_TOL_DEG)
    if upright:  # stood up by another's pivot
        res.X_WO_goal = X_now
        if res.unknown:  # its goal: on its tallest face, the one it stands on
            res.goal_up_O = goal_face_up_O(scene.objects[i], X_now)
            if not on_tallest_face(scene.objects[i], X_now):
                res.failure = "perception"
                res.detail = "seen on its tallest face, but it is not: not handled"
        elif tilt_now > UPRIGHT_TOL_DEG:
            res.failure = "perception"
            res.detail = f"seen upright, but tilted {tilt_now:.0f} deg: not handled"
    else:
        _pivots(run, res, edge, run.seed * 100 + i + 30 * attempt)


def attempt_object(run: Rollout, res: ObjectResult, edge: int | None, attempt: int) -> None:
    """Attempt ``attempt`` (0 the first) at object ``res.index``: plan, execute and check it; a
    failure is labelled in ``res``, never raised (except the caller's own bad ``edge``)."""
    data = run.ctrl.data
    res.attempts += 1
    res.plan_s = 0.0
    res.failure, res.detail, res.plan = "", "", None
    res.belief, res.perceived_success, res.blockers = None, None, frozenset()
    t_sim, t_wall = data.time, time.perf_counter()
    try:
        _attempted(run, res, edge, attempt)
    except PlanningFailure as err:
        res.failure, res.detail = err.reason, err.detail
        res.grasps_tried += err.grasps_tried
        res.blockers = err.blockers - {res.index}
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
    if run.recorder is not None and res.plan is not None:
        with run.spans("record_s"):
            run.recorder.log_plan_result(res.plan, res.pivot_trace)
