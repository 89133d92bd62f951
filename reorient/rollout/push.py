"""Pushing a neighbour aside (or the blocked object itself) when no grasp of an object plans.

:func:`push_to_free` is the last resort of a scene's handling (:mod:`reorient.rollout.episode`):
for an object whose every grasp met another object in the collision checks (the planner's
``blockers``), after the other objects have been handled and it has been planned again, it tries
straight pushes (:func:`reorient.planning.push.plan_push`) in order of cost:

- of each blocker that has not been stood up yet, then of the object itself;
- away from the other object (the two centres' line), or along the pushed object's own long
  axis either way (sliding it past the other: two objects lying flank to flank leave no room for
  the hand between them, but their ends are free);
- by ``PUSH_DISTANCES``, the shortest first.

A push is kept only if it is predicted to free the grasp: with the pushed object moved by the
push, the blocked object's pivot plans (the planner's own check, on the predicted scene) and the
pushed object's outline stays ``PUSH_CLEARANCE`` from every other object's and in the sampled
region. The first push that is predicted to free the grasp and plans is executed; then every
object is let come to rest and the push is judged: the pushed object must not have tipped (its
tilt changed by more than ``PUSH_TIP_DEG``), left the table, or moved another object
(:func:`reorient.rollout.judge.disturbed`): any of these is the push's failure, labelled ``push``.
The blocked object is then planned from where things lie.
"""

from __future__ import annotations

import numpy as np

from reorient.geometry.footprint import footprint, polygon_gap
from reorient.geometry.objects import ObjectSpec, lowest_point_height
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import PlanningFailure, dense_trajectory, plan_pivot
from reorient.planning.push import PUSH_OPENING, PushPlan, plan_push
from reorient.rollout.attempt import Rollout, check_limits, checked, planner_poses, planner_world
from reorient.rollout.judge import TABLE_TOL_M, disturbed, tilt_deg
from reorient.rollout.moves import approach, wait_for_rest
from reorient.rollout.results import ObjectResult
from reorient.sim.sampling import REGION_RADIUS

#: How far a push moves the object [m], tried shortest first.
PUSH_DISTANCES = (0.04, 0.08, 0.12)
#: Least gap a pushed object's outline keeps from every other object's [m] (predicted).
PUSH_CLEARANCE = 0.003
#: A pushed object whose tilt changes by more than this has tipped [deg].
PUSH_TIP_DEG = 15.0
#: Pushes tried per blocked object, at most (each costs a pivot plan on the predicted scene).
MAX_PUSH_CANDIDATES = 12


def _long_axis(spec: ObjectSpec, X_WO: np.ndarray) -> np.ndarray:
    """The object's longest horizontal extent's direction on the table, (2,), from its outline."""
    fp = footprint(spec, X_WO)
    c = fp - fp.mean(axis=0)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    return vt[0] / np.linalg.norm(vt[0])


def _candidates(
    poses: list[tuple[ObjectSpec, np.ndarray] | None],
    i: int,
    blockers: list[int],
    movable: set[int],
) -> list[tuple[int, np.ndarray, float]]:
    """(target, direction, distance) of the pushes to try for object ``i`` with its
    ``blockers``, cheapest first, at most ``MAX_PUSH_CANDIDATES``; only ``movable`` objects
    are pushed."""
    out = []
    seen_i = poses[i]
    assert seen_i is not None
    for distance in PUSH_DISTANCES:
        for k in blockers:
            seen_k = poses[k]
            if seen_k is None:
                continue
            away = seen_k[1][:2, 3] - seen_i[1][:2, 3]
            for target, d in (
                (k, away),
                (k, _long_axis(*seen_k)),
                (k, -_long_axis(*seen_k)),
                (i, -away),
                (i, _long_axis(*seen_i)),
                (i, -_long_axis(*seen_i)),
            ):
                n = float(np.linalg.norm(d))
                if target in movable and n > 1e-9:
                    out.append((target, d / n, distance))
    return out[:MAX_PUSH_CANDIDATES]


def _moved(X: np.ndarray, direction: np.ndarray, distance: float) -> np.ndarray:
    Y = X.copy()
    Y[:2, 3] += distance * direction
    return Y


def _clear(
    poses: list[tuple[ObjectSpec, np.ndarray] | None], target: int, X_new: np.ndarray
) -> bool:
    """Whether the target moved to ``X_new`` stays ``PUSH_CLEARANCE`` from the others' outlines
    and its centre within the sampled region's radii."""
    spec = poses[target]
    assert spec is not None
    r = float(np.linalg.norm(X_new[:2, 3]))
    if not REGION_RADIUS[0] <= r <= REGION_RADIUS[1]:
        return False
    fp = footprint(spec[0], X_new)
    return all(
        polygon_gap(fp, footprint(*p)) >= PUSH_CLEARANCE
        for k, p in enumerate(poses)
        if k != target and p is not None
    )


def _frees(
    run: Rollout,
    poses: list[tuple[ObjectSpec, np.ndarray] | None],
    i: int,
    target: int,
    X_new: np.ndarray,
    edge: int | None,
) -> bool:
    """Whether object ``i``'s pivot plans with ``target`` moved to ``X_new`` (predicted)."""
    scene, data = run.scene, run.ctrl.data
    world = planner_world(run)
    spec_t = poses[target]
    assert spec_t is not None
    T = world[target][1] if target in world else np.eye(4)
    world[target] = (X_new, T, spec_t[0])
    seen_i = poses[i]
    assert seen_i is not None
    spec_i, X_i = (seen_i[0], X_new) if target == i else seen_i
    checker = CollisionChecker(scene, data, believed=world)
    try:
        plan_pivot(
            spec_i, X_i, i, run.ik, scene.arm_q(data), scene.table_z, mode=run.mode, edge=edge,
            timing=run.timing, checker=checker,
        )  # fmt: skip
    except PlanningFailure:
        return False
    return True


def plan_freeing_push(
    run: Rollout, i: int, blockers: list[int], movable: set[int], edge: int | None
) -> PushPlan:
    """The first push (:func:`_candidates`) predicted to free object ``i``'s grasp that plans
    (pushing only ``movable`` objects).

    Raises:
        PlanningFailure: ``plan`` naming how many pushes were tried, when none does.
    """
    scene, data = run.scene, run.ctrl.data
    poses = planner_poses(run)
    world = planner_world(run)
    checker = CollisionChecker(scene, data, believed=world)
    tried, feasible = 0, 0
    failures = []
    for target, d, distance in _candidates(poses, i, blockers, movable):
        seen = poses[target]
        assert seen is not None
        X_new = _moved(seen[1], d, distance)
        if not _clear(poses, target, X_new):
            continue
        tried += 1
        # The push's own plan first: it fails more often, and costs less than the prediction.
        try:
            push = plan_push(
                seen[0], seen[1], target, d, distance, run.ik, scene.arm_q(data), scene.table_z,
                checker,
            )  # fmt: skip
        except PlanningFailure as err:
            failures.append(err.detail)
            continue
        feasible += 1
        if _frees(run, poses, i, target, X_new, edge):
            return push
    why = f"; e.g. {failures[0]}" if failures else ""
    raise PlanningFailure(
        "plan",
        f"no push frees its grasp ({tried} pushes clear of the others tried, {feasible} planned, "
        f"none predicted to free it{why})",
    )


def execute_push(run: Rollout, res: ObjectResult, push: PushPlan, seed: int) -> None:
    """Close the fingers (to ``PUSH_OPENING``), approach the pre-push pose, descend, push,
    lift; each motion checked against the Panda's limits as the pivot's are (``res``'s worst
    ratio, the motion named ``push approach``, ``push descent``, ``push``, ``push lift``)."""
    ctrl = run.ctrl
    ctrl.gripper(close=False, opening=PUSH_OPENING)
    approach(
        run.scene, ctrl, push.q_pre, seed, run.spans,
        lambda n, tr: check_limits(run, res, f"push {n}", tr),
    )  # fmt: skip
    for name, path, duration in (
        ("push descent", push.descent, push.descent_duration),
        ("push", push.push, push.push_duration),
        ("push lift", push.lift, push.descent_duration),
    ):
        ctrl.follow(checked(run, res, name, dense_trajectory(path, duration, ctrl.dt)))


def push_to_free(
    run: Rollout, results: list[ObjectResult], res: ObjectResult, edge: int | None, seed: int
) -> None:
    """Plan, execute and judge the push that frees ``res``'s grasp (see the module docstring);
    counts it in ``res.pushes``. Raises ``PlanningFailure``: ``plan`` when no push frees it,
    ``push`` when the push tipped its object, pushed it off the table or moved another."""
    scene, data, i = run.scene, run.ctrl.data, res.index
    if not res.blockers:
        raise PlanningFailure("plan", "no neighbour named in its planning failures to push")
    # An object already stood up is not pushed (a standing object topples); the blocked one and
    # the fallen neighbours are.
    movable = {i} | {k for k in res.blockers if not results[k].interim_success}
    push = plan_freeing_push(run, i, sorted(res.blockers), movable, edge)
    before = [scene.object_pose(data, k) for k in range(len(results))]
    tilt0 = tilt_deg(scene.objects[push.target], before[push.target])
    execute_push(run, res, push, seed)
    res.pushes += 1
    wait_for_rest(scene, run.ctrl, range(len(results)))
    X_t = scene.object_pose(data, push.target)
    spec_t = scene.objects[push.target]
    where = f"push {res.pushes} (object {push.target}, {1e3 * push.distance:.0f} mm)"
    if abs(tilt_deg(spec_t, X_t) - tilt0) > PUSH_TIP_DEG:
        raise PlanningFailure("push", f"{where} tipped it over")
    if lowest_point_height(spec_t, X_t, scene.table_z) < -TABLE_TOL_M:
        raise PlanningFailure("push", f"{where} pushed it off the table")
    others = [
        k
        for k in range(len(results))
        if k != push.target
        and disturbed(scene.objects[k], before[k], scene.object_pose(data, k), scene.table_z)
    ]
    if others:
        raise PlanningFailure("push", f"{where} moved object(s) {others}")
    moved = float(np.linalg.norm(X_t[:2, 3] - before[push.target][:2, 3]))
    res.detail = f"{where}: moved {1e3 * moved:.0f} mm"


def pushable(res: ObjectResult) -> bool:
    """Whether an object's last attempt failed in planning with neighbours in the way (its
    ``blockers``) and executed nothing: a push may free it."""
    return res.failure in ("plan", "ik") and res.pivot_trace is None and bool(res.blockers)


__all__ = ["PUSH_CLEARANCE", "PUSH_DISTANCES", "PUSH_TIP_DEG", "execute_push",
           "plan_freeing_push", "push_to_free", "pushable"]  # fmt: skip
