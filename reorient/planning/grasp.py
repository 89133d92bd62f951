"""Grasp on the side of the object opposite the pivot edge, fingers closing along the edge.

For an object lying on the table, the pivot edge is at the bottom of one end; the grasp is at the
other end, from above: the tool frame G (the ``tcp`` site) has

- ``z_G`` (along the fingers) pointing down through the object's thickness axis,
- ``y_G`` (the closing axis) along the edge direction ``u`` (either sign: both are offered, since
  the hand is symmetric under a half turn and one of them keeps the wrist inside its joint range),
- the tcp at mid-thickness of the grasped end, so the pads squeeze it across its width, raised
  if needed so the fingertips clear the table.

During a rigid pivot this frame turns with the object about the edge, which is what drives the
hand toward the table near the end (notebook 03); with rotational slippage only its position
follows the arc.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reorient.geometry.edges import (
    GRASP_MARGIN,
    GRASP_SLAB_DEPTH,
    GRIPPER_MAX_OPENING,
    PivotScrew,
    far_direction,
)
from reorient.geometry.obb import OrientedBox

#: How far in from the object's far end face the tcp sits [m] (pads are 17 mm wide).
GRASP_INSET = 0.015
#: Lowest tcp height above the table [m]: the fingertips reach about 9 mm below the tcp.
MIN_TCP_HEIGHT = 0.016
#: Distance of the pregrasp above the grasp, along -z_G [m].
PREGRASP_DISTANCE = 0.10


@dataclass(frozen=True, eq=False)
class Grasp:
    """A grasp of an object for a pivot.

    Attributes:
        X_WG: Pose of the tcp at the grasp, shape (4, 4).
        X_WG_pregrasp: Pose above the grasp from which the hand descends, shape (4, 4).
        X_OG: The grasp relative to the object, ``inv(X_WO) @ X_WG``, shape (4, 4).
        width: Object width between the pads [m].
        closing_sign: +1 when ``y_G`` is along the edge axis ``u``, -1 when against it.
    """

    X_WG: np.ndarray
    X_WG_pregrasp: np.ndarray
    X_OG: np.ndarray
    width: float
    closing_sign: int


class GraspError(ValueError):
    """No grasp fits this object and edge (the reason is the message)."""


def _grasp_axes(box: OrientedBox, edge_index: int) -> tuple[np.ndarray, float, np.ndarray]:
    """Far direction ``a`` (edge toward the grasp end), the box length along it, and the
    thickness axis ``t`` (the remaining box axis, pointing up)."""
    a, length = far_direction(box, edge_index)
    t = np.cross(a, box.R_WB[:, int(box.edge_axis[edge_index])])
    return a, length, t if t[2] >= 0.0 else -t


def grasp_candidates(
    box: OrientedBox,
    screw: PivotScrew,
    X_WO: np.ndarray,
    table_z: float,
    max_opening: float = GRIPPER_MAX_OPENING,
    margin: float = GRASP_MARGIN,
) -> list[Grasp]:
    """Both grasps (closing axis along +u and -u) at the far end of the object from the edge.

    Args:
        box: The object's oriented box in world.
        screw: The pivot (its ``edge_index``, axis ``u`` and ``grasp_width`` are used).
        X_WO: The object's pose, shape (4, 4).
        table_z: Table height [m].
        max_opening: Gripper opening [m].
        margin: Clearance the open fingers keep from the object [m].

    Returns:
        Two grasps, ``closing_sign`` +1 first.

    Raises:
        GraspError: The object is too wide for the gripper at the grasp location.
    """
    if screw.grasp_width > max_opening - margin:
        raise GraspError(
            f"grasp width {screw.grasp_width * 1000:.1f} mm exceeds the opening "
            f"{max_opening * 1000:.0f} mm minus a {margin * 1000:.0f} mm margin"
        )
    a, length, t = _grasp_axes(box, screw.edge_index)
    u = screw.u / np.linalg.norm(screw.u)
    p = box.center + a * (0.5 * length - GRASP_INSET)
    if box.points_W is not None:
        # Centre the grasp on the object's points near the far end (the bottle's cap is off-centre).
        pts = box.points_W
        depth = (pts - p) @ a
        near = np.abs(depth) <= 0.5 * GRASP_SLAB_DEPTH
        if np.any(near):
            for axis in (u, t):
                proj = pts[near] @ axis
                p = p + axis * (0.5 * (proj.min() + proj.max()) - p @ axis)
    if p[2] - table_z < MIN_TCP_HEIGHT:
        p = p + t * (MIN_TCP_HEIGHT - (p[2] - table_z)) / max(t[2], 1e-6)
    z_G = -t
    grasps = []
    for sign in (1, -1):
        y_G = sign * u
        x_G = np.cross(y_G, z_G)
        X = np.eye(4)
        X[:3, :3] = np.column_stack([x_G, y_G, z_G])
        X[:3, 3] = p
        pre = X.copy()
        pre[:3, 3] = p - PREGRASP_DISTANCE * z_G
        grasps.append(Grasp(X, pre, np.linalg.inv(X_WO) @ X, screw.grasp_width, sign))
    return grasps
