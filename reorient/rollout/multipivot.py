"""Plans of one or more pivots: what the next pivot of an object's plan through its pivot graph
brings vertical, from where the last one left the object (every object, however it was placed)."""

from __future__ import annotations

import numpy as np

from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.planning.pivot import (
    PlanningFailure,
)

#: The most pivots of one object's plan through its pivot graph.
MAX_PIVOTS = 3


#: :func:`next_pivot`'s answer when the object is upright.
UPRIGHT = np.zeros(3)


def next_pivot(obj: ObjectSpec, X: np.ndarray, pivots: int, step: int) -> np.ndarray | None:
    """What the next pivot of an object ``obj`` at pose ``X`` (the planner's view of it: the
    simulator's pose, or with perception the belief of a look made after the last pivot) brings
    vertical: None, one of its upright axes (the last pivot of its plan: for an object lying on
    its side, the only one); else, where its plan through its pivot graph
    (:mod:`reorient.geometry.stable`) from where it rests now has more pivots, the inward normal
    of the first pivot's target face in world (squared to the planning box's edges), (1, 3);
    ``UPRIGHT`` if a pivot already stood it up (``step`` > 0 is a pivot after the first;
    ``pivots`` counts those made, for the failure's words).

    Raises:
        PlanningFailure: ``no_edge`` if it rests on a face from which no graspable pivots lead
            upright.
    """
    shape = object_model(obj)
    R = X[:3, :3]
    pose = shape.resting_pose(R)
    plan = shape.graph.plan(pose.index)
    if plan is None:
        raise PlanningFailure(
            "no_edge",
            f"after {pivots} pivot(s) it rests on pose {pose.index}, from which no graspable "
            "pivots lead upright",
        )
    if not plan:
        return UPRIGHT if step else None  # tilted within its upright face: the planner's call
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
