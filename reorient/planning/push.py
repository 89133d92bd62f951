"""Pushing a fallen object along the table with closed fingers, to free a neighbour's grasp.

On a crowded table an object's every grasp can be blocked by a neighbour lying against it: the
fingers are wider than their pads (each finger's hull reaches up to 26 mm beyond its pad toward
the knuckle), so an object lying flank to flank with another within about 22 mm cannot be
grasped across its width, however the fingers open. No order of handling helps two such objects
(each blocks the other), so one of them is moved: the hand, fingers closed and pointing down,
its fingertips ``PUSH_TIP_HEIGHT`` above the table, is lowered ``PUSH_STANDOFF`` behind the
object and pushes it in a straight line along the table, then lifts straight up.

The pusher is the nearly closed fingers: their flat sides (``x_G`` along the push, so both
fingers, about 42 mm across, meet the object and do not turn it much) or, where the palm across
the push would meet a neighbour, one finger's outer face (``y_G`` along the push). Which pushes
are tried (which object, which way, how far) and whether one frees the grasp is decided by the
caller (:func:`reorient.rollout.push.push_to_free`); here one push is planned: its pre-push pose
above the start, the descent, the push and the lift through the analytic IK grid (the hand's
yaws in turn), collision-checked against everything but the pushed object (the push itself) and
everything (the descent; the lift, but the pushed object, which the pusher leaves touching).

A pushed lying object slides, or rolls if it is round; the push is low (its contact below the
object's centre of mass) to keep it from tipping, and its outcome is measured after it settles.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from reorient.geometry.footprint import footprint
from reorient.geometry.objects import ObjectSpec
from reorient.planning.ik import PandaIK
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import (
    DESCENT_DURATION,
    PlanningFailure,
    joint_limited_duration,
    straight_line,
)

#: Height of the closed fingertips above the table during a push [m] (the tcp is 9 mm above the
#: fingertips): low on the object's flank, below its centre of mass, clear of the table.
PUSH_TIP_HEIGHT = 0.006
#: Distance from the fingertips to the tcp along the fingers [m].
TIP_BELOW_TCP = 0.009
#: How far the nearly closed fingers reach from the tcp along the push [m]: across the fingers
#: (``x_G``, their width) and along the closing axis (``y_G``, a finger's hull up to its knuckle).
PUSHER_REACH = {"x": 0.0105, "y": 0.029}
#: The hand's yaws tried, in order: the push along ``x_G`` (both fingers' flat sides meet the
#: object, the palm across the push) either way round, then along ``y_G`` (one finger's outer
#: face, the palm along the push line: clear of a neighbour lying beside the pushed object).
PUSH_YAWS = (("x", 1), ("x", -1), ("y", 1), ("y", -1))
#: The fingers' forward leans tried, in order [rad]: upright, then leaning so that the palm
#: (its underside 46 mm above the fingertips, reaching 31 mm along the push with ``x_G`` along
#: it) stays behind an object taller than that. Only upright with ``y_G`` along the push (the
#: palm's 0.2 m length along it: leaning puts its end on the table).
PUSH_PITCHES = tuple(np.deg2rad(a) for a in (0.0, 35.0))
#: Where along the object's rear the pusher is placed, as fractions of the half-width across the
#: push from the centre, tried in order: the centre (a straight slide), then off it either way,
#: where a neighbour leaves no room for the hand at the centre (the object turns a little).
PUSH_OFFSETS = (0.0, 0.5, -0.5)
#: How far behind the object's outline the pusher's face starts [m].
PUSH_STANDOFF = 0.01
#: Height of the pre-push pose above the push's start, and of the lift after it [m].
PUSH_LIFT = 0.10
#: Fingers' speed along the push [m/s]: slow, so the object slides rather than being struck.
PUSH_SPEED = 0.05
#: Waypoints of the push line, and of the descent and the lift (about 1 cm apart: the
#: collision checks' resolution, finer than a finger's 10 mm thickness).
PUSH_WAYPOINTS = 15
PUSH_LINE_WAYPOINTS = 11
#: Each finger's opening while pushing [m]: nearly closed, the pads not pressed on each other.
PUSH_OPENING = 0.002


@dataclass(frozen=True, eq=False)
class PushPlan:
    """One straight push of object ``target`` along the table.

    Attributes:
        target: The pushed object's index.
        direction: Unit push direction on the table, shape (2,).
        distance: How far the object is to move [m] (the fingers travel ``PUSH_STANDOFF`` more).
        X_WG_start: Tcp pose where the push starts (the pusher ``PUSH_STANDOFF`` behind the
            object), shape (4, 4).
        q_pre: Arm configuration at the pre-push pose above it, shape (7,) [rad].
        descent: Configurations from the pre-push pose down to the start, shape (k, 7) [rad].
        push: Configurations along the push, shape (k, 7) [rad].
        lift: Configurations of the lift straight up after it, shape (k, 7) [rad].
        push_duration: Duration of the push [s].
        descent_duration: Duration of the descent and of the lift, each [s].
    """

    target: int
    direction: np.ndarray
    distance: float
    X_WG_start: np.ndarray
    q_pre: np.ndarray
    descent: np.ndarray
    push: np.ndarray
    lift: np.ndarray
    push_duration: float
    descent_duration: float


def push_start_pose(
    obj: ObjectSpec,
    X_WO: npt.ArrayLike,
    direction: npt.ArrayLike,
    table_z: float,
    yaw: tuple[str, int] = PUSH_YAWS[0],
    pitch: float = 0.0,
    offset: float = 0.0,
) -> np.ndarray:
    """The tcp pose from which the nearly closed fingers push ``obj`` along ``direction`` (2,):
    the hand's axis ``yaw[0]`` (``"x"`` or ``"y"``) along ``yaw[1] * direction``, the fingers
    down and leaning ``pitch`` [rad] forward (the fingertips lead, the palm stays back from a
    tall object), the pusher's face (``PUSHER_REACH``) ``PUSH_STANDOFF`` behind the object's
    outline (its footprint), across the push at ``offset`` times the outline's half-width from
    its centre, the fingertips ``PUSH_TIP_HEIGHT`` above the table; shape (4, 4)."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    across = np.array([-d[1], d[0]])
    fp = footprint(obj, X_WO)
    back = float((fp @ d).min())  # the outline's rear along the push
    side = fp @ across
    centre = 0.5 * (side.min() + side.max()) + 0.5 * offset * (side.max() - side.min())
    axis, sign = yaw
    c, s = np.cos(pitch), np.sin(pitch)
    # The pusher's front: its reach, tilted, and the fingertips below the tcp, leaning forward.
    reach = PUSHER_REACH[axis] * c + TIP_BELOW_TCP * s
    xy = (back - PUSH_STANDOFF - reach) * d + centre * across
    d3 = np.array([d[0], d[1], 0.0])
    z_G = s * d3 - c * np.array([0.0, 0.0, 1.0])
    a = (c * d3 + s * np.array([0.0, 0.0, 1.0])) * (1.0 if sign >= 0 else -1.0)  # _|_ z_G
    x_G = a if axis == "x" else np.cross(a, z_G)  # y_G = z_G x x_G = a for "y"
    X = np.eye(4)
    X[:3, :3] = np.column_stack([x_G, np.cross(z_G, x_G), z_G])
    X[:3, 3] = [xy[0], xy[1], table_z + PUSH_TIP_HEIGHT + TIP_BELOW_TCP * c]
    return X


def plan_push(
    obj: ObjectSpec,
    X_WO: npt.ArrayLike,
    target: int,
    direction: npt.ArrayLike,
    distance: float,
    ik: PandaIK,
    q_now: npt.ArrayLike,
    table_z: float,
    checker: CollisionChecker | None = None,
) -> PushPlan:
    """Plan a straight push of object ``target`` (``obj`` at ``X_WO``) by ``distance`` [m] along
    the table direction ``direction`` (2,): the pre-push pose ``PUSH_LIFT`` above the start, the
    descent, the push (the fingers travel ``PUSH_STANDOFF + distance``) and the lift, one path
    through the analytic IK grid near ``q_now``, the pusher's places ``PUSH_OFFSETS``, the
    hand's yaws ``PUSH_YAWS`` and leans ``PUSH_PITCHES`` tried in order (the first that plans is
    kept). With a ``checker`` the
    descent must touch nothing, and the push nothing but the pushed object (nor the lift, which
    starts touching it), the fingers at ``PUSH_OPENING``.

    Raises:
        PlanningFailure: ``ik`` (no path within the joint limits) or ``plan`` (a collision),
            naming the yaws tried.
        ValueError: For a non-positive distance or a zero direction.
    """
    d = np.asarray(direction, dtype=float)
    if not distance > 0.0 or not np.linalg.norm(d) > 0.0:
        raise ValueError(f"a push needs a distance > 0 m and a direction, got {distance}, {d}")
    d = d / np.linalg.norm(d)
    reasons = []
    for offset, yaw, pitch in itertools.product(PUSH_OFFSETS, PUSH_YAWS, PUSH_PITCHES):
        if yaw[0] == "y" and pitch:  # leaning along the palm's length puts its end on the table
            continue
        X0 = push_start_pose(obj, X_WO, d, table_z, yaw, pitch, offset)
        how = f"{yaw[1]:+d}{yaw[0]} {np.degrees(pitch):.0f} deg at {offset:+.1f}"
        X_pre, X1 = X0.copy(), X0.copy()
        X_pre[2, 3] += PUSH_LIFT
        X1[:2, 3] += (PUSH_STANDOFF + distance) * d
        X_up = X1.copy()
        X_up[2, 3] += PUSH_LIFT
        down = straight_line(X_pre, X0, PUSH_LINE_WAYPOINTS)
        along = straight_line(X0, X1, PUSH_WAYPOINTS, timing="cubic")
        up = straight_line(X1, X_up, PUSH_LINE_WAYPOINTS)
        path = np.concatenate([down, along[1:], up[1:]])
        res = ik.solve_path_grid(path, q_ref=q_now)
        if not res.success:
            reasons.append(f"{how}: {res.reason}")
            continue
        k0, k1 = PUSH_LINE_WAYPOINTS, PUSH_LINE_WAYPOINTS + PUSH_WAYPOINTS - 1
        descent, push, lift = res.q[:k0], res.q[k0 - 1 : k1], res.q[k1 - 1 :]
        if checker is not None:
            hit = _first_contact(checker, descent, ())
            hit = hit or _first_contact(checker, push, (target,))
            hit = hit or _first_contact(checker, lift, (target,))
            if hit:
                reasons.append(f"{how}: {hit}")
                continue
        speed = (PUSH_STANDOFF + distance) / PUSH_SPEED
        return PushPlan(
            target=target,
            direction=d,
            distance=float(distance),
            X_WG_start=X0,
            q_pre=descent[0].copy(),
            descent=descent,
            push=push,
            lift=lift,
            push_duration=max(speed, joint_limited_duration(push)),
            descent_duration=max(
                DESCENT_DURATION, joint_limited_duration(descent), joint_limited_duration(lift)
            ),
        )
    reason = "plan" if any("collides" in r for r in reasons) else "ik"
    raise PlanningFailure(reason, f"push of object {target}: " + "; ".join(reasons))


def _first_contact(checker: CollisionChecker, q: np.ndarray, ignore: tuple[int, ...]) -> str:
    """'' if every configuration of ``q`` is free with the fingers at ``PUSH_OPENING``
    (``ignore``'s contacts allowed), else which waypoint collides with what."""
    for k, qk in enumerate(q):
        if not checker.is_free(qk, PUSH_OPENING, ignore_objects=set(ignore)):
            hits = checker.contacts(qk, PUSH_OPENING, set(ignore))[:2]
            pairs = ", ".join(f"{a} - {b}" for a, b in hits)
            return f"collides at waypoint {k}: {pairs}"
    return ""
