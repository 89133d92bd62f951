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
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from reorient.geometry.footprint import footprint, polygon_gap
from reorient.geometry.objects import UPRIGHT_TOL_DEG
from reorient.perception.perceive import (
    Perceiver,
    PerceptionConfig,
)
from reorient.planning.critic import Critic
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import (
    PIVOT_MODES,
    PlanningFailure,
)
from reorient.rollout.attempt import Rollout, attempt_object
from reorient.rollout.controller import Controller, settle
from reorient.rollout.judge import (
    EXCLUDED_LABELS,
    disturbed,
    judge,
    on_tallest_face,
)
from reorient.rollout.look import Eyes, look, perceived_moved
from reorient.rollout.moves import approach, wait_for_rest
from reorient.rollout.order import handling_order, searched_order
from reorient.rollout.progress import ProgressBar
from reorient.rollout.push import push_to_free, pushable
from reorient.rollout.recording import RolloutRecorder
from reorient.rollout.results import (
    HOME_MOVE,
    ObjectResult,
    SceneResult,
    Spans,
    initial_pose_stats,
)
from reorient.rollout.video import VideoRecorder
from reorient.sim.panda import FINGER_JOINTS, HOME_Q
from reorient.sim.physics import Physics, PoseNoise
from reorient.sim.sampling import PlacedObject
from reorient.sim.scene import Scene, build_scene

#: Simulated time after the whole scene before judging [s] (at least 1 s, as the metric requires).
FINAL_HOLD = 1.0
#: Rounds of planning again, after every object has been tried, for objects whose planning
#: failed with one of ``RETRY_FAILURES`` when another object has moved since (a neighbour stood
#: up can free a grasp or path). Then a round of pushes for those whose grasps are still blocked
#: by a neighbour (:mod:`reorient.rollout.push`), each pushed free planned again at once, and a
#: last round of planning again.
RETRY_ROUNDS = 2
RETRY_FAILURES = ("ik", "plan", "perception")


def _unknown(placed: Sequence[PlacedObject], perception: PerceptionConfig) -> list[int]:
    """The objects whose kind the robot is not told (indices).

    Raises:
        ValueError: If there are any and the planner does not read the cameras.
    """
    unknown = [k for k, p in enumerate(placed) if p.unknown]
    if unknown and not perception.uses_cameras:
        raise ValueError(
            f"objects {unknown} have no model: they are planned from what the cameras see, which "
            "needs depth perception (PerceptionConfig('depth'))"
        )
    return unknown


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
    critic: Critic | None = None,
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
        critic: A learned critic that orders each plan's candidates
            (:mod:`reorient.planning.critic`; it never skips a check), or None.
    """
    if mode not in PIVOT_MODES:
        raise ValueError(f"Unknown mode {mode!r}; valid modes: {PIVOT_MODES}")
    wall0 = time.perf_counter()
    spans = Spans()
    perception = perception or PerceptionConfig()
    perception.check_kinds([p.spec.kind for p in placed])
    unknown = _unknown(placed, perception)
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
    recorder, video = _recorders(scene, spans, cbs, rrd_path, video_path, perception)
    ctrl = Controller(scene, data, cbs)
    run = Rollout(scene, ctrl, ik, mode, timing, seed, spans, recorder, pose_noise, critic=critic)
    if perception.uses_cameras:
        with spans("perceive_s"):
            perceiver = Perceiver(
                scene, perception, np.random.default_rng([seed, 5]), cameras=("overhead",),
                unknown=unknown,
            )  # fmt: skip
        run.eyes = Eyes(perceiver, seed * 100 + 98, recorder)
    # Everything at rest before the first move, so that an object rolling onto its resting side
    # is not taken for one disturbed by the first object's handling.
    wait_for_rest(scene, ctrl, range(len(placed)))
    results = _starting_results(scene, data, placed, mode, perception)
    _handle_all(run, results, list(edges) if edges is not None else [None] * len(placed), progress)
    _go_home(run, results)
    _close(run, (recorder, video, progress))
    with spans("judge_s"):
        _judge_all(scene, data, results)
    wall = time.perf_counter() - wall0
    timings = spans.seconds
    timings["mj_step_s"], timings["callbacks_s"] = ctrl.step_s, ctrl.callback_s
    timings["other_s"] = wall - sum(v for k, v in timings.items() if k != "other_s")
    return SceneResult(scene, results, wall, float(data.time), timings, ctrl.steps)


def _close(run: Rollout, closers: Sequence[Any]) -> None:
    """Close the recorders and the progress bar (``None`` s skipped) and the cameras."""
    with run.spans("record_s"):
        for closer in closers:
            if closer is not None:
                closer.close()
    if run.eyes is not None:
        with run.spans("perceive_s"):
            run.eyes.perceiver.close()


def _recorders(
    scene: Scene,
    spans: Spans,
    cbs: list,
    rrd_path: str | Path | None,
    video_path: str | Path | None,
    perception: PerceptionConfig,
) -> tuple[RolloutRecorder | None, VideoRecorder | None]:
    """The Rerun recording and the video asked for, their per-step callbacks added to ``cbs``."""
    recorder: RolloutRecorder | None = None
    video: VideoRecorder | None = None
    if rrd_path is not None:
        with spans("record_s"):
            recorder = RolloutRecorder(
                scene, rrd_path, every=10, perception=perception.uses_cameras
            )
            recorder.log_static_scene()
        fingers = [scene.model.joint(n).qposadr[0] for n in FINGER_JOINTS]
        rec = recorder

        def log_step(d: Any) -> None:
            if rec.log_state(d):
                rec.log_scalars({"gripper/opening_m": float(d.qpos[fingers].sum())})

        cbs.append(log_step)
    if video_path is not None:
        with spans("record_s"):
            video = VideoRecorder(scene, video_path)
        cbs.append(video)
    return recorder, video


def _starting_results(
    scene: Scene,
    data: Any,
    placed: Sequence[PlacedObject],
    mode: str,
    perception: PerceptionConfig,
) -> list[ObjectResult]:
    """One result per object as the scene starts, at rest: where and how it lies, labelled
    ``already_upright`` or ``unreachable`` (not tried) where that is so."""
    results = [
        ObjectResult(
            i,
            p.spec.kind,
            p.spec.label(),
            mode,
            scene.object_pose(data, i),
            perception=perception.source,
            unknown=p.unknown,
        )
        for i, p in enumerate(placed)
    ]
    outlines = [footprint(scene.objects[r.index], r.X_WO_initial) for r in results]
    for res in results:
        res.extras.update(initial_pose_stats(scene.objects[res.index], res.X_WO_initial))
        gaps = [
            polygon_gap(outlines[res.index], o) for k, o in enumerate(outlines) if k != res.index
        ]
        res.extras["initial_gap_m"] = min(gaps) if gaps else None
        if res.extras["initial_tilt_deg"] <= UPRIGHT_TOL_DEG:
            res.failure, res.detail = "already_upright", "upright before anything moved"
        elif res.unknown and on_tallest_face(scene.objects[res.index], res.X_WO_initial):
            res.failure = "already_upright"
            res.detail = "on its tallest face before anything moved: the goal of an unknown object"
        elif "initial_pose_index" in res.extras and res.extras["planned_pivots"] is None:
            res.failure = "unreachable"
            pose, p = res.extras["initial_pose_index"], res.extras["initial_pose_probability"]
            res.detail = f"no graspable pivots to upright from resting pose {pose} (p = {p:.3f})"
    return results


def _handle_all(
    run: Rollout,
    results: list[ObjectResult],
    edges: list[int | None],
    progress: ProgressBar | None,
) -> None:
    """Every object in its handling order (:func:`searched_order` from the first guess
    :func:`handling_order`), then up to ``RETRY_ROUNDS``
    rounds for those whose planning failed while another object has moved since, a round of
    pushes for those still blocked by a neighbour (:mod:`reorient.rollout.push`) and a last
    round of planning again; each object moved by another's handling after it had passed its
    own check is marked ``disturbed_by``. An object whose grasps are blocked by a neighbour
    still lying is pushed free at once, in the first round."""
    scene, data, eyes = run.scene, run.ctrl.data, run.eyes
    poses = None
    if eyes is not None:
        beliefs = look(scene, run.ctrl, eyes, run.spans)
        poses = [None if b is None else (b.spec, b.X_WO) for b in beliefs]
    with run.spans("plan_pivot_s"):
        order = searched_order(run, results, edges, handling_order(scene, data, edges, poses))
    # The poses of all objects (with perception: the beliefs) when each was last planned.
    seen: dict[int, list[Any]] = {}
    push_round = 1 + RETRY_ROUNDS
    for attempt in range(push_round + 2):
        if attempt == 0:
            todo = [i for i in order if results[i].failure not in EXCLUDED_LABELS]
            if progress is not None:
                progress.start(len(todo), float(data.time))
        elif attempt == push_round:  # no grasp plans for these with their neighbours in the way
            todo = [i for i in order if pushable(results[i])]
        else:  # standing up a neighbour can free a grasp or a path: plan the failures again
            if eyes is not None:
                look(scene, run.ctrl, eyes, run.spans)
            todo = [
                i for i in order if i in seen and _retry(scene, data, results[i], seen[i], eyes)
            ]
        if progress is not None and attempt:
            progress.add_objects(len(todo))
        for i in todo:
            res = results[i]
            before = [scene.object_pose(data, k) for k in range(len(results))]
            if attempt != push_round or _pushed(run, results, res, edges[i], attempt):
                attempt_object(run, res, edges[i], attempt)
            # Blocked by neighbours still lying: they block each other (flank to flank) as often
            # as not, and a neighbour stood up would block it all the more; push one aside now.
            early = attempt == 0 and pushable(res) and _lying_blockers(results, res)
            if early and _pushed(run, results, res, edges[i], attempt):
                attempt_object(run, res, edges[i], attempt)
            seen[i] = before if eyes is None else res.seen
            if progress is not None:
                progress.object_done()
            for k, X in enumerate(before):  # those that had passed their own check, moved by it
                if k != i and _moved_after_success(scene, data, results[k], X):
                    results[k].disturbed_by = i


def _lying_blockers(results: list[ObjectResult], res: ObjectResult) -> bool:
    """Whether any of the objects in the way of ``res``'s grasps is still lying (not handled, or
    handled and failed)."""
    return any(not results[k].interim_success for k in res.blockers)


def _pushed(
    run: Rollout, results: list[ObjectResult], res: ObjectResult, edge: int | None, attempt: int
) -> bool:
    """Push a neighbour (or the object itself) to free ``res``'s grasp
    (:func:`reorient.rollout.push.push_to_free`); whether it is to be planned again. A push that
    went wrong labels it ``push``; where no push frees it, it keeps its planning failure, the
    detail saying so."""
    seed = run.seed * 100 + res.index + 30 * attempt + 7
    try:
        push_to_free(run, results, res, edge, seed)
    except PlanningFailure as err:
        if err.reason == "push":
            res.failure, res.detail = err.reason, err.detail
        else:
            res.detail = f"{res.detail} | {err.detail}"
        return False
    finally:
        if run.eyes is not None:
            run.eyes.fresh = False  # the arm moved
    return True


def _go_home(run: Rollout, results: list[ObjectResult]) -> None:
    """The arm's way home after the last object and ``FINAL_HOLD`` more; an object it moved
    after it had passed its own check is marked ``disturbed_by`` ``HOME_MOVE``."""
    scene, data = run.scene, run.ctrl.data
    before = [scene.object_pose(data, k) for k in range(len(results))]
    with contextlib.suppress(PlanningFailure):  # staying put is fine: judged where they are
        approach(scene, run.ctrl, HOME_Q, run.seed * 100 + 99, run.spans)
    run.ctrl.hold(FINAL_HOLD)
    for k, X in enumerate(before):  # moved by the way home: attributed to it (index -1)
        if _moved_after_success(scene, data, results[k], X):
            results[k].disturbed_by = HOME_MOVE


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
    scene: Scene, data: Any, res: ObjectResult, seen: Sequence[Any], eyes: Eyes | None = None
) -> bool:
    """Whether an object is planned again: its last attempt failed in planning (``ik``,
    ``plan``) or perception, so nothing was executed, and another object has moved since
    (:func:`disturbed`: stood up, pushed; with perception, as the robot sees it:
    :func:`perceived_moved` between ``seen``, the beliefs of its last attempt, and the latest
    look), which may have freed its grasp, path or view; planning an unchanged scene again would
    repeat the same failure."""
    if res.failure not in RETRY_FAILURES or res.pivot_trace is not None:
        return False
    if eyes is not None:
        return any(perceived_moved(b, eyes.last[k]) for k, b in enumerate(seen) if k != res.index)
    return any(
        disturbed(scene.objects[k], X, scene.object_pose(data, k), scene.table_z)
        for k, X in enumerate(seen)
        if k != res.index
    )


def _judge_all(scene: Scene, data: Any, results: Sequence[ObjectResult]) -> None:
    """The final judgement of every object, at the end of the scene."""
    for res in results:
        X_plan = res.X_WO_goal if res.X_WO_goal is not None else res.X_WO_initial
        up = res.goal_up_O
        if res.failure in EXCLUDED_LABELS:  # not tried
            res.metrics = judge(scene, data, res.index, X_plan, res.X_WO_initial, res.failure, up)
            continue
        final = judge(scene, data, res.index, X_plan, res.X_WO_initial, up_O=up)
        if not final.success:
            # The final state decides success; the label says why it failed: moved by another
            # object's handling (or the arm's way home) after it had passed its own check, else
            # what went wrong while planning or executing it, else what is wrong with the final
            # state (one that passed its own check and was not moved: its own motion since).
            label = "disturbed" if res.disturbed_by is not None else res.failure
            if label:
                final = judge(scene, data, res.index, X_plan, res.X_WO_initial, label, up)
        res.metrics = final
