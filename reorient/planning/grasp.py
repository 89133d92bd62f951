"""Grasp on the side of the object opposite the pivot edge, fingers closing along the edge.

For an object lying on the table, the pivot edge is at the bottom of one end; the grasp is at the
other end, from above: the tool frame G (the ``tcp`` site) has

- ``z_G`` (along the fingers) pointing down through the object's thickness axis,
- ``y_G`` (the closing axis) along the edge direction ``u`` (either sign: both are offered, since
  the hand is symmetric under a half turn and one of them keeps the wrist inside its joint range),
- the tcp at mid-thickness of the grasped end, so the pads squeeze it across its width, raised
  if needed so the fingertips clear the table.

When the object is to turn in the hand (rotational slippage), its far end sweeps an arc about the
tcp: a point at distance ``d`` above the tcp and ``inset`` beyond it rises to about
``sqrt(inset^2 + d^2)`` above it, and must stay below the palm (:func:`sweep_clearance`). The
grasp is then moved nearer the top face, or nearer the end, until the sweep clears the palm by
``SWEEP_MARGIN`` (:func:`grasp_candidates` with ``turn_in_hand``).

During a rigid pivot this frame turns with the object about the edge, which is what drives the
hand toward the table near the end (notebook 03); with rotational slippage only its position
follows the arc.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from reorient.geometry.edges import (
    GRASP_MARGIN,
    GRASP_SLAB_DEPTH,
    GRIPPER_MAX_OPENING,
    PivotScrew,
    far_direction,
)
from reorient.geometry.obb import OrientedBox
from reorient.sim.panda import FINGER_OPEN, palm_extent

#: How far in from the object's far end face the tcp sits [m] (pads are 17 mm wide).
GRASP_INSET = 0.015
#: Lowest tcp height above the table [m]: the fingertips reach about 9 mm below the tcp.
MIN_TCP_HEIGHT = 0.016
#: Distance of the pregrasp above the grasp, along -z_G [m].
PREGRASP_DISTANCE = 0.10
#: Clearance kept between the palm and an object turning in the hand [m].
SWEEP_MARGIN = 0.003
#: Insets tried, in order, when the sweep needs the grasp nearer the end [m]; the pads are 17 mm
#: wide, so 10 mm still puts them fully on the object.
SWEEP_INSETS = (GRASP_INSET, 0.010)
#: Step of the grasp's raise toward the top face while searching for a clear sweep [m].
SWEEP_RAISE_STEP = 0.002
#: Pitches of the hand about the closing axis tried by default, in order [rad]: straight down
#: first, then tilted either way (the hand's pitch is free; near the base a tilted hand keeps the
#: elbow off its joint limit). The slip grasps' family; a rigid grasp turns with the object and
#: gets a wider one (``reorient.planning.pivot.rigid_grasp_family``).
GRASP_PITCHES = tuple(np.deg2rad(a) for a in (0.0, 25.0, -25.0, 50.0, -50.0))
#: Angle step of the sweep check [rad].
SWEEP_ANGLE_STEP = np.deg2rad(5.0)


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


def finger_opening(width: float, margin: float | None = GRASP_MARGIN) -> float:
    """How far each finger opens for a grasp of ``width`` [m]: the fingers open only as wide as
    the grasp needs plus ``margin`` in all (half of it on either side of the object), at most
    the full stroke ``FINGER_OPEN``; ``margin=None`` opens them fully. With the default margin
    every grasp keeps the clearance the widest one (70 mm in the 80 mm hand) has always had, and
    a neighbour lying beside the object meets no more finger than it must."""
    if margin is None:
        return FINGER_OPEN
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ValueError(f"the opening's margin must be >= 0 m (or None: fully open), got {margin}")
    return float(min(FINGER_OPEN, 0.5 * (width + margin)))


#: The open fingers' hull in the tool frame G, per finger, beyond its pad [m]: across the
#: fingers (x_G), outward from the pad's face (y_G; 15 mm at the tip, 26 mm toward the knuckle)
#: and along the fingers (z_G, from the knuckle to the tip).
FINGER_HULL = ((-0.0105, 0.0105), (0.0, 0.026), (-0.045, 0.009))


def _box_distance(points: np.ndarray, box: OrientedBox) -> np.ndarray:
    """Signed distances of ``points`` (k, 3) to ``box`` (negative inside) [m]."""
    local = (points - box.X_WB[:3, 3]) @ box.X_WB[:3, :3]
    q = np.abs(local) - 0.5 * box.extents
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


def finger_clearance(grasp: Grasp, opening: float, boxes: Sequence[OrientedBox]) -> float:
    """How far the open fingers at ``grasp`` (each ``opening`` from the tcp) stay from the
    nearest of ``boxes`` (the neighbours' planning boxes) [m], from a grid of points over each
    finger's hull (``FINGER_HULL``); inf without neighbours. A cost for ranking grasps, not a
    collision check (the planner's checker decides)."""
    if not boxes:
        return float("inf")
    (x0, x1), (y0, y1), (z0, z1) = FINGER_HULL
    g = np.stack(np.meshgrid(np.linspace(x0, x1, 3), np.linspace(y0, y1, 3),
                             np.linspace(z0, z1, 5), indexing="ij"), -1).reshape(-1, 3)  # fmt: skip
    pts = []
    for side in (1.0, -1.0):
        local = g * [1.0, side, 1.0] + [0.0, side * opening, 0.0]
        pts.append(local @ grasp.X_WG[:3, :3].T + grasp.X_WG[:3, 3])
    P = np.concatenate(pts)
    return float(min(_box_distance(P, b).min() for b in boxes))


class GraspError(ValueError):
    """No grasp fits this object and edge (the reason is the message)."""


def _grasp_axes(box: OrientedBox, edge_index: int) -> tuple[np.ndarray, float, np.ndarray]:
    """Far direction ``a`` (edge toward the grasp end), the box length along it, and the
    thickness axis ``t`` (the remaining box axis, pointing up)."""
    a, length = far_direction(box, edge_index)
    t = np.cross(a, box.R_WB[:, int(box.edge_axis[edge_index])])
    return a, length, t if t[2] >= 0.0 else -t


def profile_points(box: OrientedBox) -> np.ndarray:
    """Object points whose turn about the closing axis can reach the palm, in world, (k, 3):
    the scan's points when the box has them, else its 12 edges sampled every 5 mm (a box's and a
    lying cylinder's outline across the closing axis)."""
    if box.points_W is not None:
        return np.asarray(box.points_W, dtype=float)
    s = np.linspace(0.0, 1.0, 2 + int(np.ceil(float(box.extents.max()) / 0.005)))[:, None, None]
    e = box.edges  # (12, 2, 3)
    return (e[None, :, 0] + s * (e[None, :, 1] - e[None, :, 0])).reshape(-1, 3)


def sweep_clearance(
    points_W: np.ndarray, X_WG: np.ndarray, axis_W: np.ndarray, theta: float
) -> float:
    """Smallest clearance between the palm and object points turning in the hand [m].

    The object turns by ``theta`` [rad] about ``axis_W`` (the pivot axis ``u``, parallel to the
    closing axis) through the tcp while the hand keeps its orientation, so in the tcp frame G a
    point ``p_G`` moves to ``R(phi) p_G``. The palm is the slab ``|x_G| <= half-length`` at
    ``z_G <= -gap`` (:func:`reorient.sim.panda.palm_extent`); the clearance is the height of the
    highest point over it below the palm, minimised over ``phi`` in ``[0, theta]``. Negative: the
    object would hit the palm.
    """
    return float(sweep_clearances(points_W, X_WG[:3, :3], X_WG[None, :3, 3], axis_W, theta)[0])


def sweep_clearances(
    points_W: np.ndarray, R_WG: np.ndarray, p_WG: np.ndarray, axis_W: np.ndarray, theta: float
) -> np.ndarray:
    """:func:`sweep_clearance` for the tcp at each of the positions ``p_WG`` (k, 3) with one
    orientation ``R_WG`` (3, 3), all at once (the grasp search's heights), shape (k,) [m]."""
    gap, half = palm_extent()
    p_G = points_W @ R_WG  # the points in G's axes, before the tcp's offset
    o_G = p_WG @ R_WG  # (k, 3): the tcp in the same axes
    a_G = R_WG.T @ (axis_W / np.linalg.norm(axis_W))
    reach = gap + half + 0.02  # farther points cannot reach the palm
    close = np.linalg.norm(p_G[None, :, :] - o_G[:, None, :], axis=2) < reach  # (k, P)
    near = close.any(axis=0)
    phi = np.linspace(0.0, theta, 2 + int(theta / SWEEP_ANGLE_STEP))
    R = Rotation.from_rotvec(phi[:, None] * a_G).as_matrix()  # every angle at once, (A, 3, 3)
    rel = p_G[None, near, :] - o_G[:, None, :]  # (k, P', 3)
    # Only the turned points' x (over the palm's length?) and z (its height) are needed: two
    # contractions of one row each cost a quarter of the full (k, A, P', 3) one, and give the
    # same values bit for bit (the same three products summed in the same order).
    x = np.einsum("aj,kpj->kap", R[:, 0], rel)  # (k, A, P')
    z = np.einsum("aj,kpj->kap", R[:, 2], rel)
    mask = (np.abs(x) <= half) & close[:, None, near]
    z = np.where(mask, z, np.inf)  # points over the palm
    return z.reshape(len(p_WG), -1).min(axis=1, initial=np.inf) + gap  # z_G of the palm: -gap


def grasp_candidates(
    box: OrientedBox,
    screw: PivotScrew,
    X_WO: np.ndarray,
    table_z: float,
    max_opening: float = GRIPPER_MAX_OPENING,
    margin: float = GRASP_MARGIN,
    turn_in_hand: float = 0.0,
    max_raise: float = 0.0,
    pitches: Sequence[float] = GRASP_PITCHES,
    raises: Sequence[float] = (0.0,),
) -> list[Grasp]:
    """Both grasps (closing axis along +u and -u) at the far end of the object from the edge.

    Args:
        box: The object's oriented box in world.
        screw: The pivot (its ``edge_index``, axis ``u`` and ``grasp_width`` are used).
        X_WO: The object's pose, shape (4, 4).
        table_z: Table height [m].
        max_opening: Gripper opening [m].
        margin: Clearance the open fingers keep from the object [m].
        turn_in_hand: How far the object turns in the hand during the pivot [rad]: ``theta``
            with rotational slippage, 0 with a rigid grasp. The grasp is moved (raised toward
            the top face by up to ``max_raise``, or nearer the end, in ``SWEEP_INSETS``) until
            :func:`sweep_clearance` over that turn (for a rigid grasp: at the start, a tall
            object's top against the palm) is at least ``SWEEP_MARGIN``; if nothing clears,
            the grasp with the most clearance is returned, for the planner's collision check
            of the held object to judge.
        max_raise: How far above mid-thickness the tcp may move [m].
        pitches: Pitches of the hand about the closing axis [rad], in the order tried.
        raises: Heights of the tcp above mid-thickness to start from [m], in the order tried for
            each pitch (the sweep's search raises a grasp from there up to ``max_raise``).

    Returns:
        Two grasps (``closing_sign`` +1 first) per pitch and raise, pitch-major, in order.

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
    pts = profile_points(box)
    grasps = []
    for pitch, lift in itertools.product(pitches, raises):
        # Fingers down through the thickness axis, pitched about the closing axis.
        z_G = Rotation.from_rotvec(pitch * u).apply(-t)
        frame = np.eye(4)
        frame[:3, :3] = np.column_stack([np.cross(u, z_G), u, z_G])  # x_G, y_G, z_G (sign +1)
        best: tuple[float, np.ndarray] | None = None
        ups = np.arange(lift, max(lift, max_raise) + 1e-9, SWEEP_RAISE_STEP)
        for inset in SWEEP_INSETS:  # the lowest height that clears, else the clearest of all
            at = _grasp_points(box, a, length, t, u, table_z, inset, ups)
            c = sweep_clearances(pts, frame[:3, :3], at, screw.u, turn_in_hand)
            k = int(np.argmax(c >= SWEEP_MARGIN)) if (c >= SWEEP_MARGIN).any() else int(c.argmax())
            if best is None or c[k] > best[0]:
                best = (float(c[k]), at[k])
            if best[0] >= SWEEP_MARGIN:
                break
        assert best is not None
        p = best[1]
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


def _grasp_points(
    box: OrientedBox,
    a: np.ndarray,
    length: float,
    t: np.ndarray,
    u: np.ndarray,
    table_z: float,
    inset: float,
    raises: np.ndarray,
) -> np.ndarray:
    """The tcp positions (k, 3) [m]: ``inset`` in from the far end, centred across and through
    the object (on the scan's points near the end, when the box has them), raised by each of
    ``raises`` (k,) along the thickness axis ``t``, and high enough for the fingertips to clear
    the table."""
    p = box.center + a * (0.5 * length - inset)
    if box.points_W is not None:
        # Centre the grasp on the object's points near the far end (the bottle's cap is off-centre).
        pts = box.points_W
        depth = (pts - p) @ a
        near = np.abs(depth) <= 0.5 * GRASP_SLAB_DEPTH
        if np.any(near):
            for axis in (u, t):
                proj = pts[near] @ axis
                p = p + axis * (0.5 * (proj.min() + proj.max()) - p @ axis)
    P = p + np.asarray(raises, dtype=float)[:, None] * t
    low = P[:, 2] - table_z < MIN_TCP_HEIGHT
    P[low] += t * ((MIN_TCP_HEIGHT - (P[low, 2] - table_z)) / max(t[2], 1e-6))[:, None]
    return P
