"""The order a scene's objects are handled in: one whose goal would block another's grasp goes
after it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from reorient.geometry.edges import GRIPPER_MAX_OPENING, choose_pivot_edge
from reorient.geometry.footprint import footprint, polygon_gap, rectangle
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.planning.grasp import GRASP_PITCHES, grasp_candidates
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
