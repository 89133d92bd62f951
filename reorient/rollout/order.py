"""The order a scene's objects are handled in: one whose goal would block another's grasp goes
after it (:func:`handling_order`, a fixed rule on the objects' outlines), refined by a search
over the objects' plans (:func:`searched_order`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from reorient.geometry.edges import GRIPPER_MAX_OPENING, choose_pivot_edge
from reorient.geometry.footprint import footprint, polygon_gap, rectangle
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.planning.grasp import GRASP_PITCHES, grasp_candidates
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import PivotPlan, PlanningFailure, check_plan, plan_pivot
from reorient.rollout.attempt import Rollout, planner_poses, planner_world
from reorient.rollout.judge import EXCLUDED_LABELS
from reorient.rollout.results import ObjectResult
from reorient.sim.sampling import CLEARANCE
from reorient.sim.scene import Scene

#: Half the side of the square kept free around a grasp point for the fingers [m]: half the
#: opening plus the fingers' thickness.
GRASP_REACH = 0.5 * GRIPPER_MAX_OPENING + 0.02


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


#: Objects whose footprints come within this of another's are planned ahead, to order them [m]:
#: farther apart, neither's hand (the fingers reach ``GRASP_REACH`` around a grasp point) nor
#: its goal (the object stood up beside its pivot edge) can meet the other's.
INTERACT_GAP = 0.05


def searched_order(
    run: Rollout,
    results: Sequence[ObjectResult],
    edges: Sequence[int | None],
    first_guess: Sequence[int],
) -> list[int]:
    """The handling order from a search over plans: every object lying within ``INTERACT_GAP``
    of another is planned as things lie (planning only, nothing moves), and

    - an object whose goal (where its pivot stands it) would be in the way of another's plan
      (its descent, pivot or retreat, or the held object: :func:`check_plan` with it standing at
      its goal) goes after that one;
    - an object whose grasps are blocked by a neighbour goes after it where the neighbour's
      removal to its goal frees it (its pivot plans with the neighbour there);

    the rest, and the ties and cycles, keep the order of ``first_guess`` (the fixed rule,
    :func:`handling_order`). Objects far from all others are not planned ahead: nothing of theirs
    can meet anything else's. The order is a first plan: each object is planned again from the
    measured state when its turn comes, and the failures are retried (and pushed free) after.
    """
    scene, data = run.scene, run.ctrl.data
    poses = planner_poses(run)
    todo = [i for i in first_guess if results[i].failure not in EXCLUDED_LABELS]
    prints = {i: footprint(*p) for i, p in enumerate(poses) if p is not None}
    near = [
        i
        for i in todo
        if i in prints
        and any(k != i and polygon_gap(prints[i], fp) < INTERACT_GAP for k, fp in prints.items())
    ]
    if len(near) < 2:
        return list(first_guess)
    world = planner_world(run)
    plans: dict[int, PivotPlan] = {}
    blocked: dict[int, frozenset[int]] = {}
    for i in near:
        try:
            plans[i] = _plan(run, poses, i, edges[i], world)
        except PlanningFailure as err:
            blocked[i] = err.blockers
        except ValueError:
            continue
    after: dict[int, set[int]] = {i: set() for i in first_guess}  # i goes after these
    for i, plan in plans.items():
        at_goal = _with(run, world, poses, i, plan.X_WO_goal)
        checker = CollisionChecker(scene, data, believed=at_goal)
        for j, other in plans.items():
            if j != i:
                try:
                    check_plan(other, checker)
                except PlanningFailure:
                    after[i].add(j)  # i's goal blocks j's plan: j first
    for j, blockers in blocked.items():
        for i in sorted(blockers & plans.keys()):
            try:
                _plan(run, poses, j, edges[j], _with(run, world, poses, i, plans[i].X_WO_goal))
            except (PlanningFailure, ValueError):
                continue
            if j not in after[i]:
                after[j].add(i)  # i's removal frees j: i first
    order: list[int] = []
    rest = list(first_guess)
    while rest:
        ready = [i for i in rest if after[i] <= set(order)]
        pick = ready[0] if ready else rest[0]  # a cycle: the first guess
        order.append(pick)
        rest.remove(pick)
    return order


def _plan(
    run: Rollout,
    poses: Sequence[tuple[ObjectSpec, np.ndarray] | None],
    i: int,
    edge: int | None,
    world: dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]],
) -> PivotPlan:
    """Object ``i``'s pivot to upright, planned in ``world`` (the collision checker's objects,
    :class:`CollisionChecker`'s ``believed``) from the pose the planner knows."""
    scene, data = run.scene, run.ctrl.data
    seen = poses[i]
    assert seen is not None
    checker = CollisionChecker(scene, data, believed=world or None)
    return plan_pivot(
        seen[0], seen[1], i, run.ik, scene.arm_q(data), scene.table_z, mode=run.mode, edge=edge,
        timing=run.timing, checker=checker,
    )  # fmt: skip


def _with(
    run: Rollout,
    world: dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]],
    poses: Sequence[tuple[ObjectSpec, np.ndarray] | None],
    i: int,
    X_WO: np.ndarray,
) -> dict[int, tuple[np.ndarray, np.ndarray, ObjectSpec]]:
    """``world`` with object ``i`` moved to ``X_WO``."""
    seen = poses[i]
    assert seen is not None
    T = world[i][1] if i in world else np.eye(4)
    return {**world, i: (X_WO, T, seen[0])}
