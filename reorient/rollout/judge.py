"""Trial metrics, the one place where a trial is judged: upright, on the table, at rest, free of the
robot, and how far the final pose is from the planned one.

``judge`` reads object ``i`` from the current ``MjData`` (the caller has simulated at least 1 s
after release and retreat). Success is binary, as in ManiSkill's LiftPegUpright: upright within
``UPRIGHT_TOL_DEG``, lowest point within ``TABLE_TOL_M`` of the table top, at rest, touching no
part of the robot, within ``GOAL_DISTANCE`` (20 mm, horizontal) of the planned goal position,
and no failure labelled during execution.

Judgement order: a failure labelled during execution (``"no_edge"``, ``"grasp"``, ``"ik"``,
``"plan"``, ``"perception"``, ``"slip"``, ``"edge_slide"``, ``"error"``, or ``"disturbed"`` from the
scene runner)
takes precedence; otherwise the reason is the first that applies to the final state:

1. ``"collision"``: the object touches the robot;
2. ``"unstable"``: it is still moving;
3. ``"not_on_table"``: its lowest point is not within 5 mm of the table top;
4. ``"tipped"``: its tilt exceeds 5 degrees;
5. ``"edge_slide"``: it stands more than ``GOAL_DISTANCE`` from its planned goal (its edge slid).

An object upright before anything moved is not tried and is labelled ``"already_upright"``
(:data:`EXCLUDED_LABELS`: left out of success rates). The scene runner labels ``"disturbed"``
an object that another object's handling moved (:func:`disturbed`) and that failed in the end.

The metric fields are computed for every trial, failed or not, so distributions can be plotted.
Pose errors remove the object's symmetry when the object is passed (its model's: a cylinder's spin
about its axis, a box's half turns, a scan's turns about its up axis that leave it the same, and
the end-for-end flip of an object upright either way); yaw is the twist about world z of
``R_final R_planned^T`` (see ``yaw_error_deg``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from reorient.geometry.mesh_object import object_model, symmetric_error_W
from reorient.geometry.objects import UPRIGHT_TOL_DEG, ObjectSpec, lowest_point_height
from reorient.geometry.stable import resting_heights
from reorient.perception.hull import TALL_TIE
from reorient.planning.pivot import PivotPlan
from reorient.sim.scene import Scene

#: Failure labels and what each means; ``FAILURE_REASONS`` is the fixed tuple of labels.
FAILURE_DESCRIPTIONS: dict[str, str] = {
    "no_edge": "no admissible pivot edge for this pose",
    "grasp": "no grasp fits the object at the chosen edge",
    "ik": "IK fails or crosses a joint limit on the pivot, the descent or the retreat",
    "plan": "no collision-free motion: the approach (RRTConnect), or the descent, the pivot or the "
    "retreat would touch the table or another object, or the held object would hit the hand",
    "push": "a push to free its grasp of a neighbour tipped the pushed object, pushed it off the "
    "table or moved another object (reorient.rollout.push)",
    "perception": "depth perception did not see the object (occluded, off the image) when it was "
    "to be planned, or saw it upright when it was not",
    "slip": "the object slipped in or out of the grasp during the pivot",
    "edge_slide": "the pivot edge slid on the table",
    "tipped": "upright was reached but the object fell over: tilt > UPRIGHT_TOL_DEG at the end",
    "not_on_table": "lowest point off the table by > TABLE_TOL_M (on another object, the gripper)",
    "unstable": "still moving at the end (speed >= REST_SPEED or angular speed >= REST_ANG_SPEED)",
    "collision": "touching the robot at the end",
    "disturbed": "passed its own check, then moved or knocked off by another object's handling "
    "or the arm's way home (disturbed_by), failed at the end",
    "error": "an unexpected exception in this trial, recorded instead of crashing the evaluation",
    "already_upright": "upright before anything moved: not tried, left out of the success rate",
    "unreachable": "no graspable pivots lead from its resting pose to upright (the gripper's "
    "limit, found from its pivot graph before anything moved): not tried, left out of the "
    "success rate",
}
FAILURE_REASONS: tuple[str, ...] = tuple(FAILURE_DESCRIPTIONS)
#: Labels of trials that are not attempts: counted apart, left out of success rates.
EXCLUDED_LABELS: tuple[str, ...] = ("already_upright", "unreachable")
#: The labels of a trial that never moved the object: no plan was found for it. When several
#: edges and grasps were tried, the label is the last one's; the detail lists every attempt.
PLANNING_FAILURES: tuple[str, ...] = ("no_edge", "grasp", "ik", "plan")

# Every tolerance of the task, in one place. The upright tolerance is part of what "upright"
# means for an object (:data:`reorient.geometry.objects.UPRIGHT_TOL_DEG`), which the planner also
# uses to reject a pivot that would leave the object tilted; it is re-exported here.

#: Largest |lowest point - table top| that counts as standing on the table [m].
TABLE_TOL_M = 0.005
#: Success: an object is at rest below this speed of its body origin [m/s] ...
REST_SPEED = 0.01
#: ... and below this angular speed [rad/s].
REST_ANG_SPEED = 0.1
#: Before planning, an object must be still: below both speeds [m/s], [rad/s] (stricter than
#: the success test's, since the plan starts from the pose read then) for ``PLAN_REST_WINDOW``
#: [s], waited for at most ``PLAN_REST_TIMEOUT`` [s]. A bottle dropped on its side is balanced
#: for an instant on landing, where a plain settle already stops, then rolls about its axis onto
#: its resting side, and a pivot can also set a neighbour moving (see docs/history.md, Planning
#: from rest). The same speeds end :func:`reorient.rollout.controller.settle`.
PLAN_REST_SPEED = 0.002
PLAN_REST_ANG_SPEED = 0.02
PLAN_REST_WINDOW = 0.3
PLAN_REST_TIMEOUT = 5.0
#: Slip: the grasp point moves more than this in the object frame during the pivot [m] ...
SLIP_DISTANCE = 0.015
#: ... or (rigid grasp) the object turns in the hand by more than this [rad].
SLIP_ANGLE = np.deg2rad(10.0)
#: Edge slide: the pivot edge's midpoint moves more than this on the table [m].
EDGE_SLIDE_DISTANCE = 0.02
#: Success: the object ends within this horizontal distance of its planned goal position [m].
GOAL_DISTANCE = 0.02
#: Another object's handling disturbed an object that moved more than this [m] or turned more
#: than this [deg] while it was not being handled.
DISTURB_DISTANCE = 0.005
DISTURB_ANGLE_DEG = 5.0


def tilt_deg(obj: ObjectSpec, X_WO: npt.ArrayLike) -> float:
    """Smallest angle between world +z and any of the object's upright axes [deg].

    Cuboid: longest axis, either way (a cube: any axis); cylinder: its axis, either way; bottle:
    body +z only (cap up), so an upside-down bottle has a tilt of 180 degrees.

    Args:
        obj: The object.
        X_WO: Object pose in world, shape (4, 4).
    """
    axes = obj.upright_axes_W(X_WO)
    angles = np.arctan2(np.linalg.norm(axes[:, :2], axis=1), axes[:, 2])
    return float(np.degrees(angles.min()))


def _axis_tilt_deg(X_WO: npt.ArrayLike, up_O: npt.ArrayLike) -> float:
    """Angle between world +z and body axis ``up_O`` at pose ``X_WO`` [deg]."""
    u = np.asarray(X_WO, dtype=float)[:3, :3] @ np.asarray(up_O, dtype=float)
    return float(np.degrees(np.arccos(np.clip(u[2] / np.linalg.norm(u), -1.0, 1.0))))


def goal_face_up_O(obj: ObjectSpec, X_goal: npt.ArrayLike) -> np.ndarray:
    """The body axis of ``obj`` that points up when it rests on the face of its own mesh that
    matches the goal pose ``X_goal`` (its resting pose whose face normal is nearest to straight
    down there), (3,). An object with no model is planned to stand on its seen hull's tallest
    face; it is judged on the true object's resting face that the goal puts down (the hull's
    face may be tilted from it by the hull's skew), within the usual tolerance."""
    model = object_model(obj)
    pose = model.resting_pose(np.asarray(X_goal, dtype=float)[:3, :3])
    n = np.asarray(pose.normal_O, dtype=float)
    return -n / np.linalg.norm(n)


def on_tallest_face(obj: ObjectSpec, X_WO: npt.ArrayLike) -> bool:
    """Whether ``obj`` at rest at ``X_WO`` stands on one of its tallest resting poses (within
    ``TALL_TIE`` of the tallest height): where an object with no model is stood, so one that
    stands so already is not tried (``already_upright``), as a known one upright is not."""
    model = object_model(obj)
    poses = model.graph.poses
    heights = resting_heights(model.mesh, poses)
    pose = model.resting_pose(np.asarray(X_WO, dtype=float)[:3, :3])
    mine = next(h for p, h in zip(poses, heights, strict=True) if p.index == pose.index)
    return bool(mine >= heights.max() - TALL_TIE)


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    return q


def _error_rotation_W(
    X_final: npt.ArrayLike, X_planned: npt.ArrayLike, obj: ObjectSpec | None
) -> np.ndarray:
    """World-frame orientation error ``R_final R_planned^T``, the object's symmetry removed
    (:func:`reorient.geometry.mesh_object.symmetric_error_W`)."""
    R_f = np.asarray(X_final, dtype=float)[:3, :3]
    R_p = np.asarray(X_planned, dtype=float)[:3, :3]
    return R_f @ R_p.T if obj is None else symmetric_error_W(obj, R_f, R_p)


def position_error_m(X_final: npt.ArrayLike, X_planned: npt.ArrayLike) -> float:
    """Distance between the final and the planned object origins [m]."""
    d = np.asarray(X_final, dtype=float)[:3, 3] - np.asarray(X_planned, dtype=float)[:3, 3]
    return float(np.linalg.norm(d))


def rotation_error_rad(
    X_final: npt.ArrayLike, X_planned: npt.ArrayLike, obj: ObjectSpec | None = None
) -> float:
    """Angle of ``R_planned^T R_final`` for final and planned poses, shape (4, 4) [rad], in [0, pi].

    With ``obj`` given, the smallest angle over its symmetries (:func:`_error_rotation_W`; for a
    cylinder the angle between the two axes, at most pi/2). Otherwise the plain angle.
    """
    q = _quat(_error_rotation_W(X_final, X_planned, obj))
    return float(2.0 * np.arctan2(np.linalg.norm(q[1:]), abs(q[0])))


def yaw_error_deg(
    X_final: npt.ArrayLike, X_planned: npt.ArrayLike, obj: ObjectSpec | None = None
) -> float:
    """Rotation about world z left between the final and the planned orientation [deg], in [0, 180].

    The world-frame error ``R_err = R_final R_planned^T`` is split into a twist about world z and
    a swing about a horizontal axis (swing-twist decomposition); the yaw error is the twist angle:

    .. math:: \\psi = |2\\,\\mathrm{atan2}(q_z, q_w)| \\quad \\text{wrapped to } [0, \\pi],

    with ``q`` the unit quaternion of ``R_err``: a pure tilt has none, 10 degrees about z gives 10.
    With ``obj`` given its symmetry is removed first (an upright cylinder spun has none).
    """
    q = _quat(_error_rotation_W(X_final, X_planned, obj))
    psi = 2.0 * np.arctan2(q[3], q[0])
    return float(np.degrees(abs((psi + np.pi) % (2.0 * np.pi) - np.pi)))


def seed_score(
    X_final: npt.ArrayLike,
    X_planned: npt.ArrayLike,
    X_initial: npt.ArrayLike,
    obj: ObjectSpec | None = None,
) -> float:
    """The seed report's per-trial score [0-100], against the planned final pose.

    .. math::
        S = 100 \\cdot \\tfrac12 \\Big[\\max\\big(0, 1 - \\tfrac{|\\theta_{err}|}{\\pi/2}\\big)
            + \\max\\big(0, 1 - \\tfrac{\\lVert p_{err} \\rVert}{\\lVert p_{planned} - p_{initial}
            \\rVert}\\big)\\Big]

    Each term is clipped at 0 here: the study's raw formula goes negative for a failed trial (a
    rotation error above 90 degrees or a position error larger than the planned displacement).
    A planned displacement of zero makes the position term 0 unless the position error is zero.

    Args:
        X_final: Final object pose in world, shape (4, 4).
        X_planned: Planned final object pose in world, shape (4, 4).
        X_initial: Object pose before the trial, shape (4, 4).
        obj: Passed to ``rotation_error_rad`` (cylinder symmetry).
    """
    pos, disp = position_error_m(X_final, X_planned), position_error_m(X_planned, X_initial)
    s_rot = max(0.0, 1.0 - rotation_error_rad(X_final, X_planned, obj) / (0.5 * np.pi))
    s_pos = (1.0 if pos == 0.0 else 0.0) if disp == 0.0 else max(0.0, 1.0 - pos / disp)
    return float(100.0 * 0.5 * (s_rot + s_pos))


def robot_contacts(scene: Scene, data: mujoco.MjData, i: int) -> list[str]:
    """Names of the robot bodies object ``i`` touches, in body order, from ``data.contact``.

    The robot is every body in the tree rooted at ``link0`` (links, hand, fingers, any pad bodies
    added under them). ``data.contact`` must be current (after ``mj_forward`` or ``mj_step``).

    Args:
        scene: A ``reorient.sim.scene.Scene``.
        data: Its data.
        i: Object index.
    """
    m, n, obj_body = scene.model, data.ncon, scene.body_ids[i]
    robot_root = m.body_rootid[m.body("link0").id]
    b1, b2 = m.geom_bodyid[data.contact.geom1[:n]], m.geom_bodyid[data.contact.geom2[:n]]
    other = np.concatenate([b2[b1 == obj_body], b1[b2 == obj_body]])
    touched = np.unique(other[m.body_rootid[other] == robot_root])
    return [m.body(int(b)).name for b in touched]


@dataclass(frozen=True)
class TrialMetrics:
    """The judged outcome of one object's trial.

    Attributes:
        success: Upright, on the table, at rest, free of the robot, no failure during execution.
        failure: ``""`` on success, else one of ``FAILURE_REASONS``.
        tilt_deg: ``tilt_deg`` of the final pose [deg].
        position_error_m: Distance to the planned final position [m].
        yaw_error_deg: Yaw error against the planned final orientation [deg].
        seed_score: The seed report's score against the planned final pose [0-100].
        lowest_point_m: Lowest point above the table top [m].
        speed_m_s: Speed of the object's body origin [m/s].
        angular_speed_rad_s: Angular speed [rad/s].
        touching: Names of the robot bodies the object touches.
    """

    success: bool
    failure: str
    tilt_deg: float
    position_error_m: float
    yaw_error_deg: float
    seed_score: float
    lowest_point_m: float
    speed_m_s: float
    angular_speed_rad_s: float
    touching: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, object]:
        """A plain, JSON-friendly dict (``touching`` as a list)."""
        return {**asdict(self), "touching": list(self.touching)}


def judge(
    scene: Scene,
    data: mujoco.MjData,
    i: int,
    X_planned: npt.ArrayLike,
    X_initial: npt.ArrayLike,
    failure: str = "",
    up_O: npt.ArrayLike | None = None,
) -> TrialMetrics:
    """Judge object ``i`` in the current state (see the module docstring for the order).

    Args:
        scene: A ``reorient.sim.scene.Scene``.
        data: Its data, with contacts current (after ``mj_forward`` or ``mj_step``).
        i: Object index.
        X_planned: Planned final object pose in world, shape (4, 4).
        X_initial: Object pose before the trial, shape (4, 4).
        failure: A failure labelled during execution (``""`` if none); it takes precedence.
        up_O: The body axis that must point up, (3,), in place of its kind's upright axes: for
            an object with no model, the one its goal stands it on (:func:`goal_face_up_O`).

    Returns:
        The metrics; all fields are computed even for a failure.
    """
    if failure and failure not in FAILURE_REASONS:
        raise ValueError(f"Unknown failure {failure!r}; valid failures: {FAILURE_REASONS}")
    obj = scene.objects[i]
    X = scene.object_pose(data, i)
    v, w = scene.object_velocity(data, i)
    tilt = tilt_deg(obj, X) if up_O is None else _axis_tilt_deg(X, up_O)
    low = lowest_point_height(obj, X, scene.table_z)
    speed, ang_speed = float(np.linalg.norm(v)), float(np.linalg.norm(w))
    touching = tuple(robot_contacts(scene, data, i))
    if not failure:
        checks = (
            ("collision", bool(touching)),
            ("unstable", speed >= REST_SPEED or ang_speed >= REST_ANG_SPEED),
            ("not_on_table", abs(low) > TABLE_TOL_M),
            ("tipped", tilt > UPRIGHT_TOL_DEG),
            ("edge_slide", goal_distance_m(X, X_planned) > GOAL_DISTANCE),
        )
        failure = next((name for name, failed in checks if failed), "")
    return TrialMetrics(
        success=not failure,
        failure=failure,
        tilt_deg=tilt,
        position_error_m=position_error_m(X, X_planned),
        yaw_error_deg=yaw_error_deg(X, X_planned, obj),
        seed_score=seed_score(X, X_planned, X_initial, obj),
        lowest_point_m=low,
        speed_m_s=speed,
        angular_speed_rad_s=ang_speed,
        touching=touching,
    )


def goal_distance_m(X_final: npt.ArrayLike, X_planned: npt.ArrayLike) -> float:
    """Horizontal distance between the final and the planned position of the object [m]."""
    d = np.asarray(X_final, dtype=float)[:2, 3] - np.asarray(X_planned, dtype=float)[:2, 3]
    return float(np.linalg.norm(d))


def disturbed(
    obj: ObjectSpec, X_before: npt.ArrayLike, X_after: npt.ArrayLike, table_z: float
) -> bool:
    """Whether an object not being handled was disturbed: it moved more than
    ``DISTURB_DISTANCE`` or turned more than ``DISTURB_ANGLE_DEG``, or it is off the table."""
    A, B = np.asarray(X_before, dtype=float), np.asarray(X_after, dtype=float)
    moved = float(np.linalg.norm(B[:3, 3] - A[:3, 3]))
    turn = float(np.degrees(_angle(A[:3, :3].T @ B[:3, :3])))
    off = lowest_point_height(obj, B, table_z) < -TABLE_TOL_M
    return moved > DISTURB_DISTANCE or turn > DISTURB_ANGLE_DEG or off


def _angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def judge_pivot(
    plan: PivotPlan,
    X_WG: npt.ArrayLike,
    X_WO: npt.ArrayLike,
    X_OG_closed: npt.ArrayLike,
    X_WO_start: npt.ArrayLike | None = None,
) -> tuple[str, str, dict[str, float]]:
    """Label slip or edge slide from an executed pivot, and measure its path.

    Args:
        plan: The executed plan.
        X_WG: Tcp poses sampled during the pivot, shape (k, 4, 4).
        X_WO: Object poses at the same times, shape (k, 4, 4).
        X_OG_closed: The grasp in the object frame when the fingers had closed, shape (4, 4).
        X_WO_start: The object's pose (its own body frame) when it was planned, which fixes the
            material point that was at the planned edge; None: the plan's ``X_WO_start`` (the
            pose the planner was given). Depth perception passes the true pose: the plan's is
            the perceived one, in the belief's body frame.

    Returns:
        The failure (``"slip"``, ``"edge_slide"`` or ``""``), why in words, and the path
        statistics of the row: ``grasp_drift_m``, ``grasp_turn_deg``, ``edge_slide_m``,
        ``min_tcp_height_m``, ``manipulability_min``, ``wrist_rotation_deg`` (travel of joint 7)
        and ``joint_travel_deg``.
    """
    X_OG_c = np.asarray(X_OG_closed, dtype=float)
    X_WG, X_WO = np.asarray(X_WG, dtype=float), np.asarray(X_WO, dtype=float)
    X_OG = np.einsum("nij,njk->nik", np.linalg.inv(X_WO), X_WG)
    drift = np.linalg.norm(X_OG[:, :3, 3] - X_OG_c[:3, 3], axis=1)
    R_rel = np.einsum("ji,njk->nik", X_OG_c[:3, :3], X_OG[:, :3, :3])
    turn = np.arccos(np.clip((np.trace(R_rel, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    X_start = plan.X_WO_start if X_WO_start is None else np.asarray(X_WO_start, dtype=float)
    r_O = np.linalg.inv(X_start) @ np.append(plan.screw.point, 1.0)
    edge_W = np.einsum("nij,j->ni", X_WO, r_O)[:, :3]
    slide = np.linalg.norm(edge_W - plan.screw.point, axis=1)
    q = plan.pivot_ik.q
    stats = {
        "grasp_drift_m": float(drift.max()),
        "grasp_turn_deg": float(np.degrees(turn.max())),
        "edge_slide_m": float(slide.max()),
        "min_tcp_height_m": float(X_WG[:, 2, 3].min()),
        "manipulability_min": float(np.nanmin(plan.pivot_ik.manipulability)),
        "wrist_rotation_deg": float(np.degrees(np.abs(np.diff(q[:, 6])).sum())),
        "joint_travel_deg": float(np.degrees(np.abs(np.diff(q, axis=0)).sum())),
    }
    if drift.max() > SLIP_DISTANCE or (plan.mode == "rigid" and turn.max() > SLIP_ANGLE):
        detail = (
            f"grasp moved {1e3 * drift.max():.1f} mm, turned "
            f"{np.degrees(turn.max()):.1f} deg in the hand"
        )
        return "slip", detail, stats
    if slide.max() > EDGE_SLIDE_DISTANCE:
        return "edge_slide", f"pivot edge slid {1e3 * slide.max():.1f} mm", stats
    return "", "", stats
