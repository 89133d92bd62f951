"""Planning one pivot: edge, screw, grasp, the gripper's screw path and its IK.

The object's motion is a constant screw about the chosen edge, a pure rotation ``theta`` about the
unit axis ``u`` through ``r`` (moment ``m = r x u``). With a rigid grasp the tcp is fixed in the
object, ``X_WG(s) = D(s) X_WG(0)``: its start and end poses are written as unit dual quaternions and
interpolated with ScLERP, ``D(s) = D_1 D_12^s`` (:mod:`reorient.geometry.screw`), the path parameter
following the chosen time scaling. Each waypoint is solved by IK, warm-started from the previous
one. With rotational slippage only the grasp point's position is prescribed, and it follows the
object as it really moves: for the bottle that is a roll on its rounded base rim
(:attr:`reorient.geometry.edges.PivotScrew.rolling`), whose net displacement is the screw.

A failure is raised as :class:`PlanningFailure` with a reason from
:data:`reorient.rollout.judge.FAILURE_REASONS`; the scene runner turns it into a labelled result.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from reorient.geometry.edges import (
    GRASP_MARGIN,
    PivotScrew,
    candidate_edges,
    check_tilted,
    choose_pivot_edge,
    edge_report,
)
from reorient.geometry.mesh_object import object_model
from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.geometry.screw import (
    dual_quaternions_to_poses,
    pose_to_dual_quaternion,
    sclerp_path,
    time_scaling,
)
from reorient.planning.grasp import (
    GRASP_PITCHES,
    Grasp,
    GraspError,
    finger_clearance,
    finger_opening,
    grasp_candidates,
)
from reorient.planning.ik import IKResult, PandaIK, PathIKResult, seeds_toward
from reorient.planning.motion import (
    PANDA_ACCELERATION_LIMITS,
    PANDA_VELOCITY_LIMITS,
    SPEED_SCALE,
    CollisionChecker,
    JointTrajectory,
)
from reorient.sim import clearance
from reorient.sim.panda import FINGER_OPEN

PIVOT_MODES = ("rigid", "slip")
#: Waypoints of the pivot path solved by IK.
PIVOT_WAYPOINTS = 60
#: Mean angular speed of the pivot per grasp model [rad/s] (a 90 degree pivot in 2.0 s). Every
#: object kind pivots without a failure up to 2.0 rad/s, but the final position error grows with
#: the speed; 0.8 keeps the slip median within the 2 mm target (measured by
#: scripts/pivot_speed_limit.py; see docs/history.md, Pivot speed and cycle time).
PIVOT_SPEEDS = {"rigid": 0.8, "slip": 0.8}
#: Shortest pivot [s] (small angles).
MIN_PIVOT_DURATION = 0.6
#: Straight-line descent from the pregrasp and retreat after release: shortest durations [s]
#: (longer where the arm's joint limits ask for it, see :func:`joint_limited_duration`).
DESCENT_DURATION = 0.4
RETREAT_DISTANCE = 0.08  # [m] back along -z_G
RETREAT_LIFT = 0.06  # [m] up along world +z
RETREAT_DURATION = 0.4
LINE_WAYPOINTS = 20
#: How far below the object's arc a slip grasp's tcp is commanded at upright [m] (0 at the start,
#: ``sin^2`` of the angle turned in between), so the hand presses the object onto its edge.
SLIP_PRESS_DEPTH = 0.002
#: Step of the rigid grasp family's pitches about the closing axis [rad] (:func:`rigid_pitches`).
RIGID_PITCH_STEP = np.deg2rad(15.0)
#: Largest angle of a rigid grasp's fingers from straight down at the grasp [rad] (beyond it
#: the hand would come at the object from below its top), and at the end of the pivot (past
#: horizontal, pointing up; measured: a few such grasps are the only ones the arm reaches) [rad].
RIGID_MAX_PITCH = np.deg2rad(90.0)
RIGID_MAX_END_PITCH = np.deg2rad(150.0)
#: Smallest raise that makes a second grasp height in the rigid family [m].
RIGID_MIN_RAISE = 0.005
#: A rigid plan whose pivot takes longer than this many times the nominal (``theta`` at
#: ``PIVOT_SPEEDS``), stretched by its joints' speed limits, is kept only if no other grasp of the
#: family plans a faster one (see docs/history.md, A rigid grasp family).
RIGID_SLOW_PIVOT = 1.25
#: How many more grasps are tried for a faster rigid plan once a slow one is found.
RIGID_SLOW_SEARCH = 12


class PlanningFailure(Exception):
    """A labelled planning failure; ``reason`` is one of
    :data:`reorient.rollout.judge.FAILURE_REASONS`. ``blockers`` are the other objects a
    collision check met (the neighbours in the way of some grasp, for a push to move)."""

    def __init__(
        self,
        reason: str,
        detail: str,
        screw: PivotScrew | None = None,
        grasps_tried: int = 0,
        blockers: frozenset[int] = frozenset(),
    ) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.blockers = frozenset(blockers)
        self.detail = detail
        self.screw = screw
        #: Grasps of the family planned (IK, collision checks) before giving up.
        self.grasps_tried = grasps_tried


@dataclass(frozen=True)
class Candidate:
    """One grasp the pivot planner considered for an object, and its verdict: the planner's side
    of a record of the learning data (``plan_pivot(candidates=...)`` collects them).

    Attributes:
        edge: The OBB edge pivoted about.
        theta_deg: The pivot angle [deg].
        edge_distance_m: Horizontal distance of the edge's midpoint from the robot base [m].
        rolling: Whether the object rolls on a rounded rim (not about the edge itself).
        rank: The grasp's place in its edge's order (0: tried first).
        closing_sign: +1 when the fingers close along the edge axis, -1 against it.
        width_m: Object width between the pads [m].
        height_m: Height of the tcp at the grasp above the table [m].
        pitch_deg: Angle of the hand's approach axis (tcp z) from straight down [deg].
        lever_m: Distance of the grasp point from the pivot axis [m].
        search: The pass that considered it, ``"local"`` or ``"grid"``.
        verdict: ``"feasible"``, ``"screened"`` (the closed form found no configuration at its
            pregrasp or along its pivot: never tried), or the failure label of its planning
            (``ik``, ``plan``, ...).
        detail: Why it failed, in words ("" if feasible).
        blockers: How many other objects its collision checks met.
        duration_s: The pivot's duration if feasible [s] (None otherwise).
        q_grasp: Its grasp configuration (7 joints [rad]) where its path was solved, else None
            (the dataset names its arm branch: :func:`reorient.planning.analytic_ik.branch_of`,
            kept off the planner's path, where it would cost ~3 ms a grasp).
        chosen: Whether it is the grasp of the plan returned.
        grasp_distance_m: Horizontal distance of the grasp point (tcp) from the robot base [m].
        reach_nodes: The fewest (q7, branch) analytic IK solutions within the joint limits over
            its pregrasp and screened pivot waypoints (:func:`grasp_reach_nodes`; 0: screened
            out, -1: not screened, with the local path search).
        clearance_m: Its open fingers' clearance to the nearest neighbour's box
            (:func:`reorient.planning.grasp.finger_clearance`) [m]; None with no neighbour.
    """

    edge: int
    theta_deg: float
    edge_distance_m: float
    rolling: bool
    rank: int
    closing_sign: int
    width_m: float
    height_m: float
    pitch_deg: float
    lever_m: float
    search: str
    verdict: str
    detail: str = ""
    blockers: int = 0
    duration_s: float | None = None
    q_grasp: tuple[float, ...] | None = None
    chosen: bool = False
    grasp_distance_m: float = float("nan")
    reach_nodes: int = -1
    clearance_m: float | None = None


#: A ranked candidate whose score (a critic's chance that it plans and succeeds) is below this
#: is tried after those at or above it, which keep the planner's order (the edge farthest from
#: the base first, each edge's family in order): a calibrated critic's "more likely to fail than
#: not". Reordering every candidate by score instead chose other edges and grasps than the
#: planner's physically motivated order and lost objects to edge slides (docs/learning.md).
RANKER_DEFER_BELOW = 0.5

#: Scores of an object's candidates (higher: tried first), e.g. a learned critic's
#: (:meth:`reorient.planning.critic.Critic.ranker`); ``plan_pivot(ranker=...)``.
Ranker = Callable[[Sequence[Candidate]], np.ndarray]


def candidate(
    screw: PivotScrew,
    grasp: Grasp,
    rank: int,
    table_z: float,
    search: str,
    verdict: str,
    **outcome: object,
) -> Candidate:
    """The :class:`Candidate` of ``grasp`` (the ``rank``-th of ``screw``'s edge) with its
    verdict; ``outcome`` fills the remaining fields (``detail``, ``blockers``, ...)."""
    p = grasp.X_WG[:3, 3]
    r = p - screw.point
    lever = float(np.linalg.norm(r - (r @ screw.u) * screw.u))
    down = float(np.clip(-grasp.X_WG[2, 2], -1.0, 1.0))  # tcp z against world -z
    return Candidate(
        grasp_distance_m=float(np.hypot(p[0], p[1])),
        edge=screw.edge_index,
        theta_deg=float(np.degrees(screw.theta)),
        edge_distance_m=float(screw.base_distance),
        rolling=screw.rolling is not None,
        rank=rank,
        closing_sign=int(grasp.closing_sign),
        width_m=float(grasp.width),
        height_m=float(p[2] - table_z),
        pitch_deg=float(np.degrees(np.arccos(down))),
        lever_m=lever,
        search=search,
        verdict=verdict,
        **outcome,  # type: ignore[arg-type]
    )


@dataclass(frozen=True, eq=False)
class PivotPlan:
    """Everything needed to execute and judge one pivot.

    Attributes:
        object_index: Which object of the scene.
        mode: ``"rigid"`` or ``"slip"``.
        screw: The pivot screw (edge, theta, u, m, point).
        grasp: The grasp used.
        X_WO_start: Object pose when planned, shape (4, 4).
        X_WO_goal: Planned final object pose ``D(1) X_WO_start``, shape (4, 4).
        X_WO_path: Planned object poses, shape (n, 4, 4).
        X_WG_path: Planned tcp poses, shape (n, 4, 4).
        pivot_ik: IK along the pivot (configurations, residuals, manipulability).
        q_pregrasp: Arm configuration at the pregrasp, shape (7,) [rad].
        descent: Configurations from pregrasp to grasp, shape (k, 7) [rad].
        retreat: Configurations of the retreat after release, shape (k, 7) [rad].
        duration: Pivot duration [s].
        descent_duration: Duration of the descent [s].
        retreat_duration: Duration of the retreat [s].
        timing: Time scaling of the pivot.
        tried_edges: Edges tried before this one succeeded (empty when the default worked).
        grasps_tried: Grasps planned, this one included, over every edge tried.
        opening: How far each finger opens for the descent and after the release [m]
            (:func:`reorient.planning.grasp.finger_opening`); the descent and retreat are
            checked for collisions at it.
    """

    object_index: int
    mode: str
    screw: PivotScrew
    grasp: Grasp
    X_WO_start: np.ndarray
    X_WO_goal: np.ndarray
    X_WO_path: np.ndarray
    X_WG_path: np.ndarray
    pivot_ik: PathIKResult
    q_pregrasp: np.ndarray
    descent: np.ndarray
    retreat: np.ndarray
    duration: float
    descent_duration: float
    retreat_duration: float
    timing: str
    tried_edges: tuple[int, ...] = ()
    grasps_tried: int = 1
    opening: float = FINGER_OPEN

    def pivot_trajectory(self, dt: float) -> JointTrajectory:
        """The pivot's joint trajectory sampled at ``dt`` [s]."""
        return dense_trajectory(self.pivot_ik.q, self.duration, dt)

    def planned_poses_at(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The planned tcp and object poses at the times ``t`` (k,) [s] of an executed pivot.

        The first time is the pivot's start, so :math:`\\tau = (t - t_0) / T` with ``T`` the
        duration, the path parameter :math:`s = \\sigma(\\tau)` and the poses
        :math:`X(s) = D(s)\\, X(0)`: rigid, the constant screw that hand and object share; slip,
        the object's path (:meth:`PivotScrew.path_displacement`, the roll for the bottle) with
        the hand keeping its initial orientation (:func:`slip_tcp_path`).

        Returns:
            ``X_WG`` and ``X_WO``, each shape (k, 4, 4).
        """
        t = np.asarray(t, dtype=float)
        tau = np.clip((t - t[0]) / self.duration, 0.0, 1.0)
        move = self.screw.path_displacement if self.mode == "slip" else self.screw.displacement
        s = time_scaling(tau, self.timing)
        D = np.array([move(sk) for sk in s])
        X_WG = D @ self.X_WG_path[0]
        if self.mode == "slip":
            X_WG[:, :3, :3] = self.X_WG_path[0, :3, :3]
            X_WG[:, 2, 3] -= slip_press(s, self.screw.theta)
        return X_WG, D @ self.X_WO_start

    def hand_lowest_z(self, every: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Lowest point of the hand and finger collision geoms at the planned pivot waypoints.

        The fingers stand at half the grasp width; in slip mode the pads turn with the object,
        by the planned fraction :math:`\\sigma(\tau_k)` of the pivot
        (:func:`reorient.sim.clearance.hand_lowest_z`).

        Args:
            every: Use every k-th waypoint (the last one always).

        Returns:
            Waypoint indices (k,) and the lowest z at each, shape (k,) [m]. Waypoints are evenly
            spaced in time, so waypoint ``i`` of ``n`` is at ``i / (n - 1) * duration`` [s].
        """
        if every < 1:
            raise ValueError(f"every must be at least 1, got {every}")
        q = self.pivot_ik.q
        n = len(q)
        idx = np.unique(np.r_[np.arange(0, n, every), n - 1])
        s = time_scaling(np.linspace(0.0, 1.0, n), self.timing)[idx]
        z = clearance.hand_lowest_z(
            q[idx],
            0.5 * self.grasp.width,
            slip=self.mode == "slip",
            R_WH=self.X_WG_path[idx, :3, :3],  # the tcp site has the hand's orientation
            turn_W=(s * self.screw.theta)[:, None] * self.screw.u,
        )
        return idx, z

    def hand_clearance(self, table_z: float, every: int = clearance.CLEARANCE_EVERY) -> float:
        """Smallest height of the hand and fingers above the table along the pivot [m].

        See :meth:`hand_lowest_z`; the default ``every`` checks 21 of 60 waypoints, and the first
        call in a process also compiles the robot model (timings: see docs/history.md, Hand
        clearance from the plan).
        """
        return float(self.hand_lowest_z(every)[1].min() - table_z)


def max_grasp_raise(obj: ObjectSpec, box: OrientedBox) -> float:
    """How far above mid-thickness a slip grasp may sit to keep a turning object off the palm
    [m]: the object model's rule for every kind
    (:meth:`reorient.geometry.mesh_object.ObjectModel.grasp_raise_limit`); the grasp search
    raises a grasp only as far as the palm's clearance needs (:func:`grasp_candidates`)."""
    return object_model(obj).grasp_raise_limit(box)


def rigid_pitches(theta: float) -> tuple[float, ...]:
    """Pitches about the closing axis of the rigid grasps tried for a pivot by ``theta`` [rad],
    best first [rad].

    A rigid grasp turns with the object: a hand pitched by ``p`` at the grasp ends pitched by
    ``p + theta``. Straight down at the grasp (``p = 0``), it ends horizontal after 90 deg, its
    fingers level with the table; pitched toward the edge by half the pivot, ``p = -theta / 2``,
    it ends as far from vertical the other way, the wrist's turn split about the vertical. The
    family is every multiple of ``RIGID_PITCH_STEP`` within ``RIGID_MAX_PITCH`` of straight down
    at the grasp and ``RIGID_MAX_END_PITCH`` at the end, nearest the symmetric pitch first (in a
    measurement over 75 objects, 32 of 60 rigid plans found took -45 deg, 12 -60 deg: see
    docs/history.md, A rigid grasp family).
    """
    k = np.arange(-12, 13) * RIGID_PITCH_STEP
    ok = (np.abs(k) <= RIGID_MAX_PITCH + 1e-9) & (np.abs(k + theta) <= RIGID_MAX_END_PITCH + 1e-9)
    chosen = k[ok]
    return tuple(float(p) for p in chosen[np.argsort(np.abs(chosen + 0.5 * theta), kind="stable")])


def rigid_grasp_family(
    theta: float, max_raise: float
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The rigid grasp family for a pivot by ``theta`` [rad]: its pitches (:func:`rigid_pitches`)
    and grasp heights on the far face, mid-thickness and, where the object allows a raise of at
    least ``RIGID_MIN_RAISE``, raised toward the top face by ``max_raise`` [m]
    (:func:`max_grasp_raise`)."""
    raises = (0.0, max_raise) if max_raise >= RIGID_MIN_RAISE else (0.0,)
    return rigid_pitches(theta), raises


def pivot_duration(theta: float, mode: str, q: npt.ArrayLike | None = None) -> float:
    """Duration of a pivot by ``theta`` [rad] in grasp model ``mode``: ``theta /
    PIVOT_SPEEDS[mode]``, at least ``MIN_PIVOT_DURATION`` and, given the pivot's configurations
    ``q`` (n, 7), at least what the joint limits allow (:func:`joint_limited_duration`)."""
    if mode not in PIVOT_SPEEDS:
        raise ValueError(f"Unknown mode {mode!r}; valid modes: {PIVOT_MODES}")
    duration = max(MIN_PIVOT_DURATION, abs(theta) / PIVOT_SPEEDS[mode])
    return duration if q is None else max(duration, joint_limited_duration(q))


def joint_limited_duration(q: npt.ArrayLike, speed_scale: float = SPEED_SCALE) -> float:
    """The shortest duration [s] of :func:`dense_trajectory` through the waypoints ``q`` (n, 7)
    whose joint velocities and accelerations stay within ``speed_scale`` times the Panda's
    datasheet limits.

    The spline is the same for every duration ``T`` up to time scaling: on ``tau = t / T`` its
    derivatives are fixed, so velocity scales as ``1 / T`` and acceleration as ``1 / T^2``, and
    the bound is exact (sampled finely), not an estimate from the waypoint spacing.
    """
    q = np.asarray(q, dtype=float)
    spline = CubicSpline(np.linspace(0.0, 1.0, len(q)), q, axis=0, bc_type="clamped")
    tau = np.linspace(0.0, 1.0, 20 * len(q))
    vel = np.abs(spline(tau, 1)).max(axis=0) / (speed_scale * PANDA_VELOCITY_LIMITS)
    acc = np.abs(spline(tau, 2)).max(axis=0) / (speed_scale * PANDA_ACCELERATION_LIMITS)
    return float(max(vel.max(), np.sqrt(acc.max())))


def pivot_displacements(mode: str, screw: PivotScrew, n: int, timing: str) -> np.ndarray:
    """World displacements ``D(s_k)`` of the pivot at ``n`` waypoints evenly spaced in time,
    shape (n, 4, 4): rigid, the constant screw, ScLERP from the identity to ``D(1)`` (the hand
    and the object turn with it); slip, the object's path as it really moves
    (:meth:`PivotScrew.path_displacement`: its arc about the edge, or the roll on a rounded rim).

    They are the same for every grasp of the pivot: ScLERP is invariant under a common right
    factor, ``ScLERP(X_0, D X_0, s) = ScLERP(I, D, s) X_0``, so a grasp's tcp path is
    ``D(s) X_WG(0)`` (:func:`rigid_tcp_path`), computed once per screw for the whole family.
    """
    if mode == "slip":
        s = time_scaling(np.linspace(0.0, 1.0, n), timing)
        return np.array([screw.path_displacement(sk) for sk in s])
    dq = sclerp_path(
        pose_to_dual_quaternion(np.eye(4)),
        pose_to_dual_quaternion(screw.displacement(1.0)),
        n,
        timing,
    )
    return dual_quaternions_to_poses(dq)


def tcp_path(
    mode: str, screw: PivotScrew, X_WG0: np.ndarray, D: np.ndarray, timing: str
) -> np.ndarray:
    """Tcp poses of a pivot from the grasp ``X_WG0`` given the pivot's displacements ``D``
    (n, 4, 4) from :func:`pivot_displacements`, shape (n, 4, 4): rigid, ``D(s) X_WG0``; slip,
    the grasp point moved by ``D(s)`` and pressed down by :func:`slip_press`, the hand keeping
    its orientation (:func:`slip_tcp_path`)."""
    if mode != "slip":
        return D @ X_WG0
    n = len(D)
    s = time_scaling(np.linspace(0.0, 1.0, n), timing)
    Xs = np.repeat(X_WG0[None], n, axis=0)
    Xs[:, :3, 3] = D[:, :3, :3] @ X_WG0[:3, 3] + D[:, :3, 3]
    Xs[:, 2, 3] -= slip_press(s, screw.theta)
    return Xs


def rigid_tcp_path(screw: PivotScrew, X_WG0: np.ndarray, n: int, timing: str) -> np.ndarray:
    """Tcp poses of a rigid pivot: ScLERP from ``X_WG0`` to ``D(1) X_WG0``, shape (n, 4, 4).

    The hand carries the object, so it follows the constant screw even where a rolling object
    would not: the bottle is lifted a little off the table half way, and lands where it rolls
    (see docs/history.md, The slip path follows the roll).
    """
    dq = sclerp_path(
        pose_to_dual_quaternion(X_WG0),
        pose_to_dual_quaternion(screw.displacement(1.0) @ X_WG0),
        n,
        timing,
    )
    return dual_quaternions_to_poses(dq)


def slip_tcp_path(screw: PivotScrew, X_WG0: np.ndarray, n: int, timing: str) -> np.ndarray:
    """Tcp poses of a pivot with rotational slippage, shape (n, 4, 4).

    The grasp point moves with the object, ``p(s) = D(s) p_0`` with ``D(s)`` the object's path
    (:meth:`PivotScrew.path_displacement`: its arc about the edge, or the roll on a rounded rim),
    while the hand keeps its orientation ``R_WG(0)``; the object turns in the grasp about the
    closing axis (the pad hinges and the virtual joint), which is parallel to the edge.

    Nothing but the table contact and gravity sets the object's angle in such a grasp, so the path
    must not lift it, or the object can lose the table and swing on the pad hinges; following the
    roll keeps its rim on the table all the way (the planned lowest point stays at its starting
    height), which neither the arc about the box edge nor the constant screw does for the bottle
    (see docs/history.md, The slip path follows the roll).
    """
    s = time_scaling(np.linspace(0.0, 1.0, n), timing)
    Xs = np.repeat(X_WG0[None], n, axis=0)
    for k, sk in enumerate(s):
        D = screw.path_displacement(sk)
        Xs[k, :3, 3] = D[:3, :3] @ X_WG0[:3, 3] + D[:3, 3]
        Xs[k, 2, 3] -= slip_press(sk, screw.theta)
    return Xs


def slip_press(s: npt.ArrayLike, theta: float) -> np.ndarray:
    """How far below the object's path the slip grasp's tcp goes at path parameter ``s`` [m]:
    ``SLIP_PRESS_DEPTH * sin^2(s theta)``.

    The hand presses the object onto its edge as it rises: the more upright the object, the more
    of its weight the hand carries, and the edge holds only by friction against what is left
    (see docs/history.md, Pressing the object onto its edge).
    """
    return SLIP_PRESS_DEPTH * np.sin(np.asarray(s, dtype=float) * theta) ** 2


def object_path(screw: PivotScrew, X_WO: np.ndarray, n: int, timing: str) -> np.ndarray:
    """Planned object poses along the pivot, ``D(s) X_WO`` with ``D(s)`` the object's path
    (:meth:`PivotScrew.path_displacement`), shape (n, 4, 4)."""
    s = time_scaling(np.linspace(0.0, 1.0, n), timing)
    return np.array([screw.path_displacement(si) @ X_WO for si in s])


def straight_line(X_a: np.ndarray, X_b: np.ndarray, n: int, timing: str = "quintic") -> np.ndarray:
    """Poses from ``X_a`` to ``X_b`` moving the position on a line, same orientation, (n, 4, 4)."""
    s = time_scaling(np.linspace(0.0, 1.0, n), timing)
    Xs = np.repeat(X_a[None], n, axis=0)
    Xs[:, :3, 3] = (1 - s)[:, None] * X_a[:3, 3] + s[:, None] * X_b[:3, 3]
    return Xs


def dense_trajectory(q: np.ndarray, duration: float, dt: float) -> JointTrajectory:
    """Joint trajectory through waypoints evenly spaced in time, sampled at ``dt``.

    The waypoints already carry the time law (they were placed at ``s = scaling(tau)``); a cubic
    spline with zero end velocities gives positions and the velocity feed-forward.
    """
    q = np.asarray(q, dtype=float)
    knots = np.linspace(0.0, duration, len(q))
    spline = CubicSpline(knots, q, axis=0, bc_type="clamped")
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    return JointTrajectory(t=t, q=spline(t), qd=spline(t, 1))


def _retreat(
    ik: PandaIK, X_WG_end: np.ndarray, q_end: np.ndarray, grid: bool = False
) -> np.ndarray:
    """IK of a retreat from the released object: back and up, else back, else up, else sideways
    toward the robot base along the hand's x axis (the open fingers straddle the object along the
    closing axis y, so a move along x slides them off it), with and without the lift.

    The sideways moves are for a tcp at the edge of the workspace, where the nearly straight arm
    cannot rise as far as any of the first three retreats asks (see docs/history.md, Sideways
    retreat). Each is followed by the local solver from the configuration at the end of the pivot;
    with ``grid``, where the local solver loses the line, by the shortest path over the analytic
    IK grid from there.
    """
    z = np.array([0.0, 0.0, 1.0])
    back = -X_WG_end[:3, 2]
    side = X_WG_end[:3, 0] - (X_WG_end[:3, 0] @ z) * z
    if np.linalg.norm(side) > 0.5:  # x_G is mostly horizontal: slide off sideways
        side /= np.linalg.norm(side)
        if side @ X_WG_end[:3, 3] > 0.0:  # toward the base (at the world origin)
            side = -side
        sideways: tuple[np.ndarray, ...] = (
            RETREAT_DISTANCE * side + RETREAT_LIFT * z,
            RETREAT_DISTANCE * side,
        )
    else:
        sideways = ()
    reasons = []
    for offset in (
        RETREAT_DISTANCE * back + RETREAT_LIFT * z,
        RETREAT_DISTANCE * back,
        RETREAT_LIFT * z,
        *sideways,
    ):
        X_to = X_WG_end.copy()
        X_to[:3, 3] += offset
        line = straight_line(X_WG_end, X_to, LINE_WAYPOINTS)
        res = ik.solve_path(line, q_end, False)
        if not res.success and grid:
            res = ik.solve_path_grid(line, q_start=q_end)
        if res.success:
            return res.q
        reasons.append(res.reason)
    raise PlanningFailure("ik", "retreat: " + "; ".join(reasons))


def _check_free(
    checker: CollisionChecker | None, q: np.ndarray, opening: float, ignore: int, what: str
) -> None:
    """Raise ``plan`` if any configuration of ``q`` (k, 7) hits the table, another object or
    the robot itself (contacts with the manipulated object ``ignore`` are expected)."""
    if checker is None:
        return
    for k, qk in enumerate(q):
        if not checker.is_free(qk, opening, ignore_objects={ignore}):
            pairs = ", ".join(f"{a} - {b}" for a, b in checker.contacts(qk, opening, {ignore})[:2])
            hit = checker.objects_hit(qk, opening, {ignore})
            raise PlanningFailure("plan", f"{what} collides at waypoint {k}: {pairs}", blockers=hit)


def _check_held(
    checker: CollisionChecker | None,
    q: np.ndarray,
    opening: float,
    index: int,
    X_WO_path: np.ndarray,
) -> None:
    """Raise ``plan`` if the held object, at its planned poses along the pivot, hits the palm or
    the fingers (other than the pads), sinks into the table or hits another object."""
    if checker is None:
        return
    for k, (qk, X_WO) in enumerate(zip(q, X_WO_path, strict=True)):
        bad = checker.held_object_contacts(qk, opening, index, X_WO)
        if bad:
            pairs = ", ".join(f"{a} - {b}" for a, b in bad[:2])
            hit = checker.held_object_hits(qk, opening, index, X_WO)
            raise PlanningFailure(
                "plan", f"held object collides at pivot waypoint {k}: {pairs}", blockers=hit
            )


@dataclass(frozen=True, eq=False)
class _PivotStage:
    """A grasp whose pivot path is solved, before its descent, retreat and collision checks
    (:func:`_finish`): enough to know the pivot's duration, which the rigid search for a faster
    plan compares before it pays for the rest.

    Attributes:
        how: The pass that solved it, ``"local"`` or ``"grid"``.
        grasp: The grasp.
        pivot: The pivot's joint path (manipulability not yet computed).
        q_grasp: The configuration at the grasp, (7,) [rad] (where the descent ends).
        X_WG_path: The tcp's poses along the pivot, (n, 4, 4).
        X_WO_path: The object's planned poses along the pivot, (n, 4, 4).
        descent_line: The descent's tcp poses, from the grasp up to the pregrasp (the order in
            which the local solver follows them from ``q_grasp``), (k, 4, 4).
    """

    how: str
    grasp: Grasp
    pivot: PathIKResult
    q_grasp: np.ndarray
    X_WG_path: np.ndarray
    X_WO_path: np.ndarray
    descent_line: np.ndarray


def _pivot_local(
    mode: str,
    ik: PandaIK,
    screw: PivotScrew,
    grasp: Grasp,
    X_WO: np.ndarray,
    q_now: np.ndarray,
    timing: str,
) -> _PivotStage:
    """The local search's pivot for one grasp: the grasp configuration from a few seeds (rigid:
    one per arm branch, each tried until the pivot's path follows from one), then the path
    followed from it by the local solver; raises ``ik``."""
    seeds = [q_now, *seeds_toward(grasp.X_WG[:3, 3], ik.lower, ik.upper)]
    if mode == "slip":
        starts: Iterator[IKResult] = iter([ik.solve_with_seeds(grasp.X_WG, seeds)])
    else:  # a rigid path that fails from one arm branch is tried from the others
        starts = ik.solve_branches(grasp.X_WG, seeds)
    start = next(starts)
    if not start.success:
        raise PlanningFailure("ik", f"grasp pose unreachable ({1e3 * start.position_error:.1f} mm)")
    # The path only once the grasp is reachable (a pure function of its inputs: the same path).
    tcp_path = slip_tcp_path if mode == "slip" else rigid_tcp_path
    X_WG_path = tcp_path(screw, grasp.X_WG, PIVOT_WAYPOINTS, timing)
    # Manipulability only for a pivot that is kept (most paths tried fail, and the descent's
    # and retreat's are not used): computed afterwards from the same configurations.
    pivot = ik.solve_path(X_WG_path, start.q, manipulability=False)
    if not pivot.success:
        for other in starts:  # rigid: the other arm branches at the grasp (slip has none)
            pivot, start = ik.solve_path(X_WG_path, other.q, manipulability=False), other
            if pivot.success:
                break
    if not pivot.success:
        raise PlanningFailure("ik", f"pivot path: {pivot.reason}")
    # The rigid grasp carries the object along the screw; in the slip grasp it rolls.
    X_WO_path = (
        object_path(screw, X_WO, PIVOT_WAYPOINTS, timing)
        if mode == "slip"
        else X_WG_path @ np.linalg.inv(grasp.X_OG)
    )
    line = straight_line(grasp.X_WG, grasp.X_WG_pregrasp, LINE_WAYPOINTS)
    return _PivotStage("local", grasp, pivot, start.q, X_WG_path, X_WO_path, line)


def _finish(
    stage: _PivotStage,
    ik: PandaIK,
    checker: CollisionChecker | None,
    object_index: int,
    opening: float = FINGER_OPEN,
) -> tuple[PathIKResult, np.ndarray, np.ndarray]:
    """The rest of a grasp's plan after its pivot: the descent to the grasp configuration (a
    straight line from the pregrasp), the retreat from the pivot's end, the collision checks;
    returns the pivot (with its manipulability), the descent (pregrasp first) and the retreat,
    or raises ``ik`` or ``plan``. The grid's pass falls back on the grid where the local solver
    loses a line."""
    grasp, grid, line = stage.grasp, stage.how == "grid", stage.descent_line
    down = ik.solve_path(line, stage.q_grasp, manipulability=False)
    if not down.success and grid:
        down = ik.solve_path_grid(line, q_start=stage.q_grasp)
    if not down.success:  # the grid's pass planned the two as one path
        what = "descent and pivot path" if grid else "descent"
        raise PlanningFailure("ik", f"{what}: {down.reason}")
    descent = down.q[::-1].copy()
    retreat = _retreat(ik, stage.X_WG_path[-1], stage.pivot.q[-1], grid=grid)
    pivot = _checked(
        ik, checker, object_index, grasp, stage.pivot, descent, retreat, stage.X_WO_path, opening
    )
    return pivot, descent, retreat


def _checked(
    ik: PandaIK,
    checker: CollisionChecker | None,
    object_index: int,
    grasp: Grasp,
    pivot: PathIKResult,
    descent: np.ndarray,
    retreat: np.ndarray,
    X_WO_path: np.ndarray,
    opening: float = FINGER_OPEN,
) -> PathIKResult:
    """The collision checks of a planned grasp (the pivot with the fingers closed on the
    object, the descent and retreat open to ``opening``, the held object along ``X_WO_path``),
    raising ``plan``; then the pivot with its manipulability, computed only for a plan that is
    kept."""
    closed = max(0.0, 0.5 * grasp.width - 0.002)
    _check_free(checker, pivot.q, closed, object_index, "pivot path")
    _check_free(checker, descent, opening, object_index, "descent")
    _check_free(checker, retreat, opening, object_index, "retreat")
    _check_held(checker, pivot.q, 0.5 * grasp.width, object_index, X_WO_path)
    return ik.path_manipulability(pivot)


def check_plan(plan: PivotPlan, checker: CollisionChecker) -> None:
    """Check a plan's motions against ``checker``'s world (another scene than the one it was
    planned in: a neighbour moved, or where it will stand after its own pivot): the pivot with
    the fingers closed, the descent and retreat at the plan's opening, the held object along
    its path; raises ``plan`` (with its ``blockers``) at the first collision."""
    closed = max(0.0, 0.5 * plan.grasp.width - 0.002)
    i = plan.object_index
    _check_free(checker, plan.pivot_ik.q, closed, i, "pivot path")
    _check_free(checker, plan.descent, plan.opening, i, "descent")
    _check_free(checker, plan.retreat, plan.opening, i, "retreat")
    _check_held(checker, plan.pivot_ik.q, 0.5 * plan.grasp.width, i, plan.X_WO_path)


def _pivot_grid(
    mode: str,
    ik: PandaIK,
    screw: PivotScrew,
    grasp: Grasp,
    X_WO: np.ndarray,
    q_now: np.ndarray,
    timing: str,
    D: np.ndarray,
) -> _PivotStage:
    """The global search's pivot for one grasp: the descent and the pivot as one path through
    the analytic IK grid, which decides whether the grasp can be planned at all and from which
    grasp configuration (one from which both are feasible, near ``q_now``); then the pivot
    followed from there by the local solver, whose least-norm steps make a smooth, fast path,
    or where it loses the path, the grid's own path (refined); raises ``ik``. ``D`` is the
    pivot's displacements (:func:`pivot_displacements`).

    :func:`plan_pivot` runs it only for an object that no grasp plans locally
    (:func:`_pivot_local`), whose paths are the faster ones where it finds one (see
    docs/history.md, Batched planning)."""
    X_WG_path = tcp_path(mode, screw, grasp.X_WG, D, timing)
    line = straight_line(grasp.X_WG_pregrasp, grasp.X_WG, LINE_WAYPOINTS)
    grid = ik.solve_path_grid(np.concatenate([line, X_WG_path[1:]]), q_ref=q_now, refine=False)
    if not grid.success:
        assert grid.failure_index is not None
        k = grid.failure_index
        where = (
            f"descent waypoint {k}"
            if k < LINE_WAYPOINTS
            else f"pivot waypoint {k - LINE_WAYPOINTS + 1}"
        )
        raise PlanningFailure("ik", f"descent and pivot path: {grid.reason} ({where})")
    q_grasp = grid.q[LINE_WAYPOINTS - 1]
    pivot = ik.solve_path(X_WG_path, q_grasp, manipulability=False)
    if not pivot.success:  # the local solver lost the path: the grid's, smoothed
        pivot = ik.solve_path_grid(X_WG_path, q_start=q_grasp)
    if not pivot.success:  # rare: the refined grid path left the limits
        raise PlanningFailure("ik", f"descent and pivot path: {pivot.reason}")
    # The rigid grasp carries the object along the screw; in the slip grasp it rolls.
    X_WO_path = D @ X_WO if mode == "slip" else X_WG_path @ np.linalg.inv(grasp.X_OG)
    return _PivotStage("grid", grasp, pivot, q_grasp, X_WG_path, X_WO_path, line[::-1])


#: A grasp whose open fingers come nearer a neighbour than this is tried after those that do not
#: (:meth:`_Search._ranked`) [m].
NEIGHBOUR_CLEARANCE = 0.01

#: Every how many waypoints a grasp's path is screened for IK solutions before it is solved.
SCREEN_EVERY = 6


def reachable_grasps(
    ik: PandaIK, mode: str, screw: PivotScrew, grasps: list[Grasp], D: np.ndarray, timing: str
) -> list[bool]:
    """Which ``grasps`` have analytic IK solutions within the joint limits at the pregrasp and
    at every ``SCREEN_EVERY``-th waypoint of the pivot (its first and last included), all grasps
    screened in one call; ``D`` the pivot's displacements (:func:`pivot_displacements`). A grasp
    failing there cannot plan, and its path is not solved."""
    return [bool(n > 0) for n in grasp_reach_nodes(ik, mode, screw, grasps, D, timing)]


def grasp_reach_nodes(
    ik: PandaIK, mode: str, screw: PivotScrew, grasps: list[Grasp], D: np.ndarray, timing: str
) -> np.ndarray:
    """For each of ``grasps``, the fewest (q7, branch) analytic IK solutions within the joint
    limits (:meth:`PandaIK.reach_nodes`) over the poses :func:`reachable_grasps` screens, shape
    (len(grasps),): 0 where some pose is out of reach."""
    if not grasps:
        return np.zeros(0, dtype=int)
    n = len(D)
    idx = np.unique(np.r_[np.arange(0, n, SCREEN_EVERY), n - 1])
    X = np.stack(
        [
            np.concatenate([g.X_WG_pregrasp[None], tcp_path(mode, screw, g.X_WG, D, timing)[idx]])
            for g in grasps
        ]
    )
    return np.min(ik.reach_nodes(X.reshape(-1, 4, 4)).reshape(len(grasps), -1), axis=1)


def plan_pivot(
    obj: ObjectSpec,
    X_WO: npt.ArrayLike,
    object_index: int,
    ik: PandaIK,
    q_now: npt.ArrayLike,
    table_z: float,
    mode: str = "rigid",
    edge: int | None = None,
    timing: str = "quintic",
    checker: CollisionChecker | None = None,
    up_axes_W: npt.ArrayLike | None = None,
    opening_margin: float | None = GRASP_MARGIN,
    candidates: list[Candidate] | None = None,
    ranker: Ranker | None = None,
) -> PivotPlan:
    """Plan the pivot of one object from its current pose.

    The pivot brings one of the object's upright axes vertical, or with ``up_axes_W`` one of
    those world directions (a pivot of a longer plan, to the next resting face: the inward
    normal of that face, which then points up).

    The edge is ``edge`` if given; otherwise the admissible edge farthest from the robot base is
    tried first and, if its grasp or path has no IK solution, the other admissible edges in order
    of distance (``tried_edges`` records the ones that failed). With a ``checker``, the pivot,
    descent and retreat must not touch the table, another object or the robot itself.

    Grasps are tried in order (slip: ``GRASP_PITCHES``; rigid: :func:`rigid_grasp_family`) and
    the first feasible one is kept, except that a rigid plan whose pivot the joints' speed limits
    stretch beyond ``RIGID_SLOW_PIVOT`` times the nominal duration starts a search of the next
    ``RIGID_SLOW_SEARCH`` grasps, and the fastest plan found is kept. With
    ``ik.path_search == "grid"`` every edge's grasps are first screened in closed form in one
    call (a grasp with no IK solution at its pregrasp or along its pivot is not tried), and an
    object that no grasp plans with the local solver gets a second pass with the global search
    over the analytic IK grid (:func:`_pivot_grid`); the detail then gives the grid's verdicts.

    The fingers open for the descent only as wide as the grasp needs plus ``opening_margin``
    (:func:`reorient.planning.grasp.finger_opening`; None: fully), and the descent and the
    retreat are checked at that opening (``PivotPlan.opening``).

    With ``candidates`` (a list) every grasp considered is appended to it as a
    :class:`Candidate` with its verdict, the returned plan's marked ``chosen``; what is planned
    does not change.

    With a ``ranker`` (a critic's scores, :mod:`reorient.planning.critic`) the grasps of every
    admissible edge it scores below ``RANKER_DEFER_BELOW`` are tried after the others
    (:meth:`_Search._sequence`): only the order changes, every check still decides.

    Raises:
        PlanningFailure: ``no_edge``, ``grasp`` or ``ik`` with the detail of the last attempt.
        ValueError: For an unknown mode, or an ``edge`` that is out of range or not admissible.
    """
    if mode not in PIVOT_MODES:
        raise ValueError(f"Unknown mode {mode!r}; valid modes: {PIVOT_MODES}")
    X_WO = np.asarray(X_WO, dtype=float)
    q_now = np.asarray(q_now, dtype=float)
    box = object_box(obj, X_WO)
    ups = obj.upright_axes_W(X_WO) if up_axes_W is None else np.atleast_2d(up_axes_W)
    # The dip below the table is tested against the box's points where it has them (a scan's
    # mesh: its box is not its shape), else against the box's corners (a primitive's exact box).
    first, screws = _screws(box, ups, table_z, edge, dip_points=True)
    finger_opening(0.0, opening_margin)  # refuses a bad margin before anything is planned
    search = _Search(
        obj, box, X_WO, object_index, ik, q_now, table_z, mode, timing, checker, opening_margin
    )
    search.log = candidates
    search.ranker = ranker
    passes = ("local", "grid") if ik.path_search == "grid" else ("local",)
    for how in passes:
        # The grid's pass only where the local one found no plan; its verdicts replace the
        # local pass's in the detail (a grasp infeasible over the whole grid is the stronger).
        search.failures = []
        plan = search.run(how, screws())
        if plan is not None:
            search.chosen(plan)
            return dataclasses.replace(plan, grasps_tried=search.tried)
    last = search.failures[-1]
    detail = "; ".join(f.detail for f in search.failures)
    blockers = frozenset().union(*(f.blockers for f in search.failures))
    raise PlanningFailure(last.reason, detail, first, search.tried, blockers)


def _screws(
    box: OrientedBox, ups: np.ndarray, table_z: float, edge: int | None, dip_points: bool
) -> tuple[PivotScrew, Callable[[], Iterator[PivotScrew]]]:
    """The first edge's screw and the edges to try in order: ``edge`` alone if given, else the
    admissible edge farthest from the base, then the others by distance (listed only if the
    first fails); raises ``no_edge`` when no edge is admissible (or ``ValueError`` for a bad
    ``edge``)."""
    if edge is not None:
        only = choose_pivot_edge(box, ups, table_z, edge=edge, dip_points=dip_points)
        return only, lambda: iter([only])
    try:
        # One edge report for the choice and the fallbacks, which would each compute the same
        # screws again, after the "already upright" check (see docs/history.md, One edge report
        # per plan).
        report = edge_report(box, check_tilted(ups), table_z, dip_points=dip_points)
        first = choose_pivot_edge(box, ups, table_z, report=report)
    except ValueError as err:
        raise PlanningFailure("no_edge", str(err)) from None

    def screws() -> Iterator[PivotScrew]:
        yield first
        yield from sorted(
            (
                s
                for s in candidate_edges(box, ups, table_z, report=report)
                if s.edge_index != first.edge_index
            ),
            key=lambda s: -s.base_distance,
        )

    return first, screws


class _Search:
    """The grasps of every edge tried in order, in one pass of :func:`plan_pivot`: ``"local"``
    (:func:`_pivot_local`) or ``"grid"`` (:func:`_pivot_grid`), each finished by
    :func:`_finish`; with ``path_search="grid"`` the grasps are screened in closed form first
    (:func:`reachable_grasps`), once per edge for both passes. Counts the grasps tried (paths
    solved) and keeps the failures of the pass."""

    def __init__(
        self,
        obj: ObjectSpec,
        box: OrientedBox,
        X_WO: np.ndarray,
        object_index: int,
        ik: PandaIK,
        q_now: np.ndarray,
        table_z: float,
        mode: str,
        timing: str,
        checker: CollisionChecker | None,
        opening_margin: float | None,
    ) -> None:
        self.obj, self.box, self.X_WO, self.index = obj, box, X_WO, object_index
        self.ik, self.q_now, self.table_z = ik, q_now, table_z
        self.mode, self.timing, self.checker = mode, timing, checker
        self.failures: list[PlanningFailure] = []
        self.tried = 0
        self.opening_margin = opening_margin
        self._edges: dict[int, tuple[list[Grasp], np.ndarray, list[bool] | None]] = {}
        #: Every grasp considered, with its verdict (None: not collected); ``_feasible`` maps a
        #: feasible grasp (by identity) to its entry, for the plan's to be marked chosen.
        self.log: list[Candidate] | None = None
        self._feasible: dict[int, int] = {}
        #: Scores the candidates for the order of trying (None: edge by edge, in order).
        self.ranker: Ranker | None = None
        #: What the screen and the ranking found of each grasp (by identity), for its
        #: Candidate: ``reach_nodes``, ``clearance_m``.
        self._facts: dict[int, dict[str, float]] = {}

    def _grasps(self, screw: PivotScrew) -> tuple[list[Grasp], np.ndarray, list[bool] | None]:
        """The edge's grasps (:func:`grasp_candidates`), its displacements and, for the grid
        search, which grasps pass the screen; computed once per edge."""
        if screw.edge_index not in self._edges:
            mode, raise_limit = self.mode, max_grasp_raise(self.obj, self.box)
            pitches, raises = (
                (GRASP_PITCHES, (0.0,))
                if mode == "slip"
                else rigid_grasp_family(screw.theta, raise_limit)
            )
            grasps = grasp_candidates(
                self.box, screw, self.X_WO, self.table_z,
                turn_in_hand=screw.theta if mode == "slip" else 0.0, max_raise=raise_limit,
                pitches=pitches, raises=raises,
            )  # fmt: skip
            grasps = self._ranked(grasps)
            screened = None
            D = np.empty(0)
            if self.ik.path_search == "grid":
                D = pivot_displacements(mode, screw, PIVOT_WAYPOINTS, self.timing)
                nodes = grasp_reach_nodes(self.ik, mode, screw, grasps, D, self.timing)
                screened = [bool(n > 0) for n in nodes]
                for g, n in zip(grasps, nodes, strict=True):
                    self._facts.setdefault(id(g), {})["reach_nodes"] = int(n)
            self._edges[screw.edge_index] = (grasps, D, screened)
        return self._edges[screw.edge_index]

    def _ranked(self, grasps: list[Grasp]) -> list[Grasp]:
        """``grasps`` with those whose open fingers come within ``NEIGHBOUR_CLEARANCE`` of a
        neighbour after the others, the nearest last; otherwise in their order. With nothing
        near, the order is the family's."""
        if self.checker is None or not grasps:
            return grasps
        boxes = self.checker.object_boxes(self.index)
        if not boxes:
            return grasps
        c = [
            finger_clearance(g, finger_opening(g.width, self.opening_margin), boxes) for g in grasps
        ]
        for g, ck in zip(grasps, c, strict=True):
            self._facts.setdefault(id(g), {})["clearance_m"] = float(ck)
        order = sorted(
            range(len(grasps)),
            key=lambda k: (
                c[k] < NEIGHBOUR_CLEARANCE,
                -c[k] if c[k] < NEIGHBOUR_CLEARANCE else 0,
                k,
            ),
        )
        return [grasps[k] for k in order]

    def run(self, how: str, screws: Iterable[PivotScrew]) -> PivotPlan | None:
        """The first plan of this pass over ``screws``, or the fastest of the slow rigid ones
        (``RIGID_SLOW_PIVOT``, ``RIGID_SLOW_SEARCH``); None if none plans.

        The search for a faster rigid plan compares pivots, whose durations are known once
        their paths are solved (:class:`_PivotStage`): a slow pivot found while the search is
        open waits, and only when it closes are the waiting ones faster than the best plan
        finished (:func:`_finish`), fastest first, until one passes. The plan kept is the one a
        search finishing every grasp at once would keep (the fastest, the earliest of equals),
        without the descents, retreats and collision checks of the slower ones.
        """
        best: PivotPlan | None = None  # the fastest of the slow rigid plans found so far
        best_key = (np.inf, 0)  # its (duration, order): the earliest of equals is kept
        slow_since = 0  # grasps tried when the first slow plan was found
        waiting: list[tuple[float, int, PivotScrew, _PivotStage, int]] = []

        def closed() -> bool:
            """The search for a faster plan has tried its RIGID_SLOW_SEARCH grasps: checked as
            each plan is found and as the next edge begins (ranked: at every grasp)."""
            return best is not None and self.tried >= slow_since + RIGID_SLOW_SEARCH

        sequence = self._sequence(how, screws, closed)
        for order, (screw, D, k, grasp, screened_in) in enumerate(sequence, 1):
            if self.ranker is not None and closed():
                break
            stage = self._pivot(how, screw, grasp, D, screened_in, k)
            if stage is None:
                continue
            duration = pivot_duration(screw.theta, self.mode, stage.pivot.q)
            fast = self.mode == "slip" or duration <= RIGID_SLOW_PIVOT * pivot_duration(
                screw.theta, self.mode
            )
            if best is not None and not fast and self.tried < slow_since + RIGID_SLOW_SEARCH:
                if (duration, order) < best_key:
                    waiting.append((duration, order, screw, stage, k))
                else:
                    self._note(screw, stage, k, "not_finished", duration)
                continue
            plan = self._finished(screw, stage, duration, k)
            if plan is None:
                continue
            if fast:
                for slow in waiting:  # the slow pivots left unfinished
                    self._note(slow[2], slow[3], slow[4], "not_finished", slow[0])
                return plan
            # A rigid path through a near-singular stretch is feasible but slow (its joints'
            # speed limits stretch the pivot): the next RIGID_SLOW_SEARCH grasps are tried for a
            # faster one.
            if best is None:
                slow_since = self.tried
            if (duration, order) < best_key:
                best, best_key = plan, (duration, order)
            if closed():
                break
        found: PivotPlan | None = None
        for duration, order, screw, stage, k in sorted(waiting, key=lambda w: w[:2]):
            if found is None and (duration, order) < best_key:
                found = self._finished(screw, stage, duration, k)
            else:  # sorted: none after the first as slow as the best is finished either
                self._note(screw, stage, k, "not_finished", duration)
        return found if found is not None else best

    def _sequence(
        self, how: str, screws: Iterable[PivotScrew], closed: Callable[[], bool]
    ) -> Iterator[tuple[PivotScrew, np.ndarray, int, Grasp, bool]]:
        """The grasps to try, as ``(screw, displacements, rank, grasp, screened in)``: edge by
        edge in order (an edge's grasps computed only when it is reached, none once ``closed``),
        or, with a ranker, every edge's grasps that pass the screen: those scored at least
        ``RANKER_DEFER_BELOW`` in that order, then the others by their scores, best first (the
        earlier of equals), then the screened-out ones. An edge with no grasp is a ``grasp``
        failure."""
        items = []
        for screw in screws:
            if self.ranker is None and closed():
                return
            try:
                grasps, D, screened = self._grasps(screw)
            except GraspError as err:
                self.failures.append(PlanningFailure("grasp", str(err), screw))
                continue
            edge = [(screw, D, k, g, screened is None or screened[k]) for k, g in enumerate(grasps)]
            if self.ranker is None:
                yield from edge
            else:
                items.extend(edge)
        if self.ranker is None or not items:
            return
        live = [it for it in items if it[4]]
        if live:
            cands = [self._candidate(s, g, k, how, "") for s, _, k, g, _ in live]
            scores = np.asarray(self.ranker(cands), dtype=float)
            ahead = scores >= RANKER_DEFER_BELOW
            later = np.flatnonzero(~ahead)
            live = [live[j] for j in np.flatnonzero(ahead)] + [
                live[j] for j in later[np.argsort(-scores[later], kind="stable")]
            ]
        yield from live
        yield from (it for it in items if not it[4])

    def _candidate(
        self, screw: PivotScrew, grasp: Grasp, rank: int, how: str, verdict: str, **outcome: object
    ) -> Candidate:
        """:func:`candidate`, with what the screen and the ranking found of ``grasp``."""
        facts = self._facts.get(id(grasp), {})
        return candidate(screw, grasp, rank, self.table_z, how, verdict, **facts, **outcome)

    def _note(
        self,
        screw: PivotScrew,
        stage: _PivotStage,
        rank: int,
        verdict: str,
        duration: float | None = None,
        err: PlanningFailure | None = None,
    ) -> None:
        """Log a grasp whose pivot was solved (``stage``): ``feasible``, ``not_finished`` (a
        slow rigid pivot the search for a faster plan never finished, slower than the plan
        kept), or the failure ``err`` of its finishing."""
        if self.log is None:
            return
        if verdict == "feasible":
            self._feasible[id(stage.grasp)] = len(self.log)
        self.log.append(
            self._candidate(
                screw, stage.grasp, rank, stage.how, verdict,
                detail="" if err is None else err.detail,
                blockers=0 if err is None else len(err.blockers),
                duration_s=duration, q_grasp=tuple(float(v) for v in stage.q_grasp),
            )
        )  # fmt: skip

    def chosen(self, plan: PivotPlan) -> None:
        """Mark the logged entry of ``plan``'s grasp as the one chosen."""
        k = self._feasible.get(id(plan.grasp))
        if self.log is not None and k is not None:
            self.log[k] = dataclasses.replace(self.log[k], chosen=True)

    def _pivot(
        self,
        how: str,
        screw: PivotScrew,
        grasp: Grasp,
        D: np.ndarray,
        screened_in: bool,
        rank: int,
    ) -> _PivotStage | None:
        """One grasp's pivot (:func:`_pivot_local` or :func:`_pivot_grid`), or None with its
        failure recorded (and logged); counts the grasp as tried unless the screen ruled it
        out."""
        edge = screw.edge_index
        if not screened_in:
            if self.log is not None:
                self.log.append(self._candidate(screw, grasp, rank, how, "screened"))
            self.failures.append(
                PlanningFailure(
                    "ik",
                    f"edge {edge}: grasp pose unreachable (no IK solution within the joint "
                    "limits at the pregrasp or along the pivot)",
                    screw,
                )
            )
            return None
        self.tried += 1
        args = (self.mode, self.ik, screw, grasp, self.X_WO, self.q_now, self.timing)
        try:
            return _pivot_grid(*args, D) if how == "grid" else _pivot_local(*args)
        except PlanningFailure as err:
            detail = f"edge {edge}: {err.detail}"
            self.failures.append(PlanningFailure(err.reason, detail, screw, blockers=err.blockers))
            if self.log is not None:
                self.log.append(
                    self._candidate(
                        screw, grasp, rank, how, err.reason, detail=err.detail,
                        blockers=len(err.blockers),
                    )
                )  # fmt: skip
            return None

    def _finished(
        self, screw: PivotScrew, stage: _PivotStage, duration: float, rank: int
    ) -> PivotPlan | None:
        """The plan of a grasp whose pivot is solved (:func:`_finish`), or None with its
        failure recorded; either way logged."""
        grasp = stage.grasp
        opening = finger_opening(grasp.width, self.opening_margin)
        try:
            pivot, descent, retreat = _finish(stage, self.ik, self.checker, self.index, opening)
        except PlanningFailure as err:
            detail = f"edge {screw.edge_index}: {err.detail}"
            self.failures.append(PlanningFailure(err.reason, detail, screw, blockers=err.blockers))
            self._note(screw, stage, rank, err.reason, err=err)
            return None
        self._note(screw, stage, rank, "feasible", duration)
        return PivotPlan(
            object_index=self.index,
            mode=self.mode,
            screw=screw,
            grasp=grasp,
            X_WO_start=self.X_WO,
            X_WO_goal=screw.displacement(1.0) @ self.X_WO,
            X_WO_path=stage.X_WO_path,
            X_WG_path=stage.X_WG_path,
            pivot_ik=pivot,
            q_pregrasp=descent[0].copy(),
            descent=descent,
            retreat=retreat,
            duration=duration,
            descent_duration=max(DESCENT_DURATION, joint_limited_duration(descent)),
            retreat_duration=max(RETREAT_DURATION, joint_limited_duration(retreat)),
            timing=self.timing,
            tried_edges=tuple(sorted({f.screw.edge_index for f in self.failures if f.screw})),
            grasps_tried=self.tried,
            opening=opening,
        )
