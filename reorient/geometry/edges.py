"""Pivot edges of an oriented box: which edges touch the table, fit the gripper and stand it up.

Section 2.1 of the study: keep the OBB edges that lie on the table and whose grasp fits in the
gripper, build the screw axis along the chosen one and pivot the object about it. The rotation
angle is measured from the pose (it is 90 degrees only for an object lying flat), and its sign
is the one that lifts the object over the edge rather than pushing it into the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import UPRIGHT_TOL_DEG
from reorient.geometry.rolling import RollingContact, rolling_contact, rotation_about, turn_about
from reorient.geometry.screw import ScrewParameters

#: Franka Hand maximum finger opening [m].
GRIPPER_MAX_OPENING = 0.08
#: Clearance kept between the object and the open fingers [m].
GRASP_MARGIN = 0.01
#: Depth of the slab of object points at the grasp end used for the grasp width [m].
GRASP_SLAB_DEPTH = 0.03
#: Largest residual tilt of the up axis after the pivot, also the "already upright" tolerance [rad].
MAX_RESIDUAL_TILT = np.deg2rad(UPRIGHT_TOL_DEG)

_Z = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class PivotScrew:
    """A pure rotation about an OBB edge, in Plücker form (Lynch and Park, Modern Robotics, 3.3).

    Attributes:
        edge_index: OBB edge (0..11) the object pivots about.
        theta: Rotation angle about ``u``, always positive [rad].
        d: Translation along the axis, 0.0 for a pivot [m].
        u: Unit axis along the edge, shape (3,); its sign makes ``theta > 0`` (right-hand rule).
        m: Moment ``r x u`` of the axis, shape (3,) [m].
        point: A point ``r`` on the axis, shape (3,) [m]: the edge midpoint, or for an object
            that rolls on a rounded rim the axis of the roll's net displacement (see
            :func:`pivot_screw`).
        up_axis_W: Object axis (world, unit) that ends vertical, shape (3,).
        grasp_width: Object width across the grasp, along ``u`` [m].
        residual_tilt: Angle between the rotated up axis and +z [rad].
        base_distance: Horizontal distance from the edge midpoint to the robot base [m].
        rolling: How the object rolls on the table along the way, when its shape is known
            (``None``: it turns about the edge itself).
    """

    edge_index: int
    theta: float
    d: float
    u: np.ndarray
    m: np.ndarray
    point: np.ndarray
    up_axis_W: np.ndarray
    grasp_width: float
    residual_tilt: float
    base_distance: float = 0.0
    rolling: RollingContact | None = None

    def displacement(self, s: float = 1.0) -> np.ndarray:
        """World displacement after a fraction ``s`` of the pivot, shape (4, 4).

        .. math:: T(s) = \\begin{bmatrix} R(u, s\\theta) & (I - R) r \\\\ 0 & 1 \\end{bmatrix},
            \\qquad X_{WO}(s) = T(s) X_{WO}(0)
        """
        return turn_about(self.point, self.u, s * self.theta)

    @property
    def screw_parameters(self) -> ScrewParameters:
        """The same screw as :class:`reorient.geometry.screw.ScrewParameters` ``(theta, d, u, m)``.

        Its unit dual quaternion (:func:`reorient.geometry.screw.dual_quaternion_from_screw`) is
        the displacement :meth:`displacement` applies: ``D(s) = D_12^s`` with the ScLERP of
        notebook 01.
        """
        return ScrewParameters(self.theta, self.d, self.u, self.m)

    def pytransform3d_parameters(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """pytransform3d's screw parameters ``(q, s_axis, h, theta)``: a point on the axis, the
        unit axis, the pitch ``h = d / theta`` [m/rad] (0 for a pivot) and the angle [rad]."""
        return self.point.copy(), self.u.copy(), self.d / self.theta, self.theta

    def path_displacement(self, s: float) -> np.ndarray:
        """World displacement of the object after a fraction ``s`` of the pivot as it really
        moves, shape (4, 4): the roll on the table (:attr:`rolling`) if known, else
        :meth:`displacement`. Both are the same at ``s = 0`` and ``s = 1``."""
        if self.rolling is None:
            return self.displacement(s)
        return self.rolling.displacement(s * self.theta)


def ground_edges(box: OrientedBox, table_z: float, tol: float = 0.005) -> np.ndarray:
    """Indices (sorted) of the edges whose two end points are within ``tol`` [m] of ``table_z``."""
    heights = box.edges[:, :, 2] - table_z
    return np.flatnonzero(np.all(np.abs(heights) <= tol, axis=1))


def _check_edge(edge_index: int) -> int:
    if not (0 <= int(edge_index) <= 11) or int(edge_index) != edge_index:
        raise ValueError(f"edge index {edge_index} out of range: valid OBB edges are 0..11")
    return int(edge_index)


def far_direction(box: OrientedBox, edge_index: int) -> tuple[np.ndarray, float]:
    """Unit direction from the edge toward the grasp end, and the box length along it [m]: the
    more horizontal of the two box axes perpendicular to the edge, pointing toward the centre."""
    i = int(box.edge_axis[edge_index])
    others = [j for j in range(3) if j != i]
    j = min(others, key=lambda k: abs(box.R_WB[2, k]))
    a = box.R_WB[:, j]
    if (box.center - box.edges[edge_index].mean(axis=0)) @ a < 0.0:
        a = -a
    return a, float(box.extents[j])


def grasp_width(box: OrientedBox, edge_index: int, slab: float = GRASP_SLAB_DEPTH) -> float:
    """Width of the object across the grasp, along the edge direction [m].

    The grasp is at the far end of the object from the edge (see :func:`far_direction`), with the
    fingers closing along the edge. A primitive is as wide as the edge is long; with
    ``box.points_W`` the width is the spread of the points along the edge within the last
    ``slab`` metres of the object, so a bottle grasped at its cap is narrower than its box.
    """
    edge_index = _check_edge(edge_index)
    length = float(box.extents[box.edge_axis[edge_index]])
    if box.points_W is None:
        return length
    p0, p1 = box.edges[edge_index]
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    a, depth = far_direction(box, edge_index)
    pts = box.points_W
    near_far = (pts - p0) @ a >= depth - min(slab, depth)
    if not np.any(near_far):
        return length
    return float(np.ptp(pts[near_far] @ u))


def _axis_name(a: np.ndarray) -> str:
    """An up axis as printed in the reasons (formatted only for a reason: array2string is slow)."""
    return np.array2string(np.round(a, 2) + 0.0, precision=2, suppress_small=True)


def _best_turn(
    box: OrientedBox,
    ups: np.ndarray,
    u0: np.ndarray,
    r: np.ndarray,
    rel_vertices: np.ndarray,
    table_z: float,
    tol: float,
) -> tuple[tuple[float, np.ndarray, float] | None, list[str]]:
    """:func:`pivot_screw`'s choice of up axis for the edge along ``u0`` through ``r``: the
    smallest turn ``(theta, axis, residual tilt)`` that lifts the centre, keeps ``rel_vertices``
    (relative to ``r``) within ``tol`` of the table and leaves at most ``MAX_RESIDUAL_TILT``;
    None if none does, with each axis's reason."""
    z_p = _Z - (_Z @ u0) * u0
    best: tuple[float, np.ndarray, float] | None = None
    reasons = []
    for a in ups:
        a = a / np.linalg.norm(a)
        a_p = a - (a @ u0) * u0
        if np.linalg.norm(a_p) < 1e-6 or np.linalg.norm(z_p) < 1e-6:
            reasons.append(f"up axis {_axis_name(a)} is parallel to the edge")
            continue
        theta = float(np.arctan2(u0 @ np.cross(a_p, z_p), a_p @ z_p))
        a_rot = rotation_about(u0, theta) @ a
        tilt = float(np.arctan2(np.linalg.norm(np.cross(a_rot, _Z)), a_rot @ _Z))
        lift = float(np.cross(theta * u0, box.center - r) @ _Z)
        if lift <= 1e-9:
            why = "would push the object into the table" if lift < 0.0 else "is zero"
            reasons.append(
                f"up axis {_axis_name(a)}: its {np.rad2deg(abs(theta)):.1f} deg pivot {why}"
            )
            continue
        if tilt > MAX_RESIDUAL_TILT:
            limit = np.rad2deg(MAX_RESIDUAL_TILT)
            reasons.append(
                f"up axis {_axis_name(a)}: residual tilt {np.rad2deg(tilt):.1f} > {limit} deg"
            )
            continue
        # The eight rotations rotation_about(u0, s * theta) in one SciPy call: the same rotation
        # vectors (s theta) u0, and SciPy converts each row of a stack as it does a single one.
        turns = Rotation.from_rotvec((np.linspace(0.125, 1.0, 8) * theta)[:, None] * u0)
        below = min(float(np.min(rel_vertices @ R[2] + r[2])) for R in turns.as_matrix())
        if below < table_z - tol:
            reasons.append(f"up axis {_axis_name(a)}: goes {table_z - below:.3f} m into the table")
            continue
        if best is None or abs(theta) < abs(best[0]):
            best = (theta, a, tilt)
    return best, reasons


def pivot_screw(
    box: OrientedBox,
    edge_index: int,
    up_axes_W: npt.ArrayLike,
    table_z: float,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    tol: float = 0.005,
    dip_points: bool = False,
) -> PivotScrew:
    """Screw that pivots the object about an edge until one of its up axes is vertical.

    For each candidate up axis ``a``, with ``a_p`` and ``z_p`` its and +z's projections on the
    plane perpendicular to the edge direction ``u``:

    .. math:: \\theta = \\operatorname{atan2}(u \\cdot (a_p \\times z_p),\\; a_p \\cdot z_p)

    The candidate is kept if the rotation lifts the centre ``c`` off the table,
    :math:`((\\theta u) \\times (c - r)) \\cdot z > 0`, no box vertex goes below the table during
    the pivot and the residual tilt is below :data:`MAX_RESIDUAL_TILT`; of those the smallest
    ``|theta|`` wins. ``u`` is then signed so that ``theta > 0``.

    If the box carries the object's points (the bottle), the object does not turn about the box
    edge: its base rim is rounded, about 8 mm radius, so the edge lies outside the object, and a
    pivot about it would lift the bottle off the table half way. The bottle rolls on its rim
    without slipping instead, and ends where the roll takes it, not at the goal of a pivot about
    the box edge. So the screw is taken about the axis of the roll's net displacement
    (:func:`rolling_contact`, :meth:`RollingContact.axis_point`, nearest the edge midpoint), a
    little above the table and inside the box edge, and :attr:`PivotScrew.rolling` keeps the roll
    for the path; the goal pose ``displacement(1)`` is where the rolled bottle stands (see
    docs/history.md, The bottle rolls on its rim).

    Args:
        box: The object's box.
        edge_index: OBB edge 0..11 (see :mod:`reorient.geometry.obb` for the numbering).
        up_axes_W: World directions that count as up, shape (k, 3)
            (:func:`reorient.geometry.objects.upright_axes`).
        table_z: Table height [m].
        base_xy: Robot base position in the plane, shape (2,) [m].
        tol: How far a vertex may dip below the table during the pivot [m].
        dip_points: Test the dip with the box's points (the object's mesh) instead of its
            corners: for a scan whose resting faces are not square to its box (the bleach
            cleanser's meet its cap axis at 96 deg), a corner of the box outside the object
            dips 11 mm while the object itself stays on the table.

    Raises:
        ValueError: If no up axis can be brought vertical by lifting about this edge.
    """
    edge_index = _check_edge(edge_index)
    ups = np.atleast_2d(np.asarray(up_axes_W, dtype=float))
    p0, p1 = box.edges[edge_index]
    u0 = (p1 - p0) / np.linalg.norm(p1 - p0)
    r = (p0 + p1) / 2.0
    # The box's corners (a property computed at each access: once here), or the object's points.
    rel_vertices = (box.points_W if dip_points and box.points_W is not None else box.vertices) - r
    best, reasons = _best_turn(box, ups, u0, r, rel_vertices, table_z, tol)
    if best is None:
        raise ValueError(f"edge {edge_index} would not stand the object up: " + "; ".join(reasons))
    theta, a, tilt = best
    u = u0 if theta >= 0.0 else -u0
    dist = float(np.linalg.norm(r[:2] - np.asarray(base_xy, dtype=float)))
    width = grasp_width(box, edge_index)
    rolling = None
    if box.points_W is not None:
        rolling = rolling_contact(box.points_W, u, abs(theta))
        r = rolling.axis_point(r)
    return PivotScrew(
        edge_index, abs(theta), 0.0, u, np.cross(r, u), r, a, width, tilt, dist, rolling
    )


#: Per edge, its screw if admissible (else None) and the reason, as :func:`edge_report` gives.
EdgeReport = list[tuple[PivotScrew | None, str]]


def edge_report(
    box: OrientedBox,
    up_axes_W: npt.ArrayLike,
    table_z: float,
    tol: float = 0.005,
    max_opening: float = GRIPPER_MAX_OPENING,
    margin: float = GRASP_MARGIN,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    dip_points: bool = False,
) -> EdgeReport:
    """For each of the 12 edges, its screw if admissible (else ``None``) and the reason.

    An edge is admissible if it lies on the table (:func:`ground_edges`), pivoting about it
    stands the object up (:func:`pivot_screw`) and its grasp width is at most
    ``max_opening - margin`` [m]; the checks run in that order and the first failure is reported.
    ``dip_points``: see :func:`pivot_screw`.
    """
    report: EdgeReport = []
    for i in range(12):
        z = box.edges[i, :, 2] - table_z
        if np.any(np.abs(z) > tol):
            report.append((None, f"not on the table (end points {z[0]:+.3f}, {z[1]:+.3f} m)"))
            continue
        try:
            screw = pivot_screw(
                box, i, up_axes_W, table_z, base_xy=base_xy, tol=tol, dip_points=dip_points
            )
        except ValueError as err:
            report.append((None, str(err).replace(f"edge {i} ", "")))
            continue
        limit = max_opening - margin
        if screw.grasp_width > limit:
            why = f"grasp too wide ({screw.grasp_width:.3f} m > {limit:.3f} m = opening - margin)"
            report.append((None, why))
        else:
            report.append((screw, "admissible"))
    return report


def candidate_edges(
    box: OrientedBox,
    up_axes_W: npt.ArrayLike,
    table_z: float,
    tol: float = 0.005,
    max_opening: float = GRIPPER_MAX_OPENING,
    margin: float = GRASP_MARGIN,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    report: EdgeReport | None = None,
) -> list[PivotScrew]:
    """Screws of the admissible edges (see :func:`edge_report`), in increasing edge index.

    ``report``, if given, is :func:`edge_report` of the same arguments, computed already.
    """
    if report is None:
        report = edge_report(box, up_axes_W, table_z, tol, max_opening, margin, base_xy)
    return [s for s, _ in report if s is not None]


def check_tilted(up_axes_W: npt.ArrayLike) -> np.ndarray:
    """The up axes, shape (k, 3); raises ValueError if the object is already upright (an up
    axis within :data:`MAX_RESIDUAL_TILT` of +z)."""
    ups = np.atleast_2d(np.asarray(up_axes_W, dtype=float))
    tilt = float(np.min(np.arccos(np.clip(ups @ _Z / np.linalg.norm(ups, axis=1), -1.0, 1.0))))
    if tilt <= MAX_RESIDUAL_TILT:
        raise ValueError(
            f"object is already upright: an up axis is {np.rad2deg(tilt):.1f} deg from +z "
            f"(tolerance {np.rad2deg(MAX_RESIDUAL_TILT):.1f} deg)"
        )
    return ups


def choose_pivot_edge(
    box: OrientedBox,
    up_axes_W: npt.ArrayLike,
    table_z: float,
    edge: int | None = None,
    base_xy: npt.ArrayLike = (0.0, 0.0),
    tol: float = 0.005,
    max_opening: float = GRIPPER_MAX_OPENING,
    margin: float = GRASP_MARGIN,
    report: EdgeReport | None = None,
    dip_points: bool = False,
) -> PivotScrew:
    """The pivot edge: ``edge`` if given and admissible, else the admissible edge farthest from
    the base (horizontal distance of the edge midpoint to ``base_xy`` [m]).

    ``report``, if given, is :func:`edge_report` of the same arguments, computed already;
    ``dip_points``: see :func:`pivot_screw`.

    Raises:
        ValueError: If ``edge`` is out of 0..11 or not admissible (the message lists the
            admissible edges and says why), if the object is already upright, or if no edge fits.
    """
    ups = check_tilted(up_axes_W)
    if edge is not None:
        edge = _check_edge(edge)
    if report is None:
        report = edge_report(box, ups, table_z, tol, max_opening, margin, base_xy, dip_points)
    screws = [s for s, _ in report if s is not None]
    admissible = [s.edge_index for s in screws]
    if edge is not None:
        screw, why = report[edge]
        if screw is None:
            raise ValueError(
                f"edge {edge} is not admissible: {why}; admissible edges: {admissible}"
            )
        return screw
    if not screws:
        ground = ground_edges(box, table_z, tol)
        if len(ground) == 0:
            low = float(np.min(box.vertices[:, 2]) - table_z)
            raise ValueError(
                "no admissible pivot edge: no OBB edge lies on the table "
                f"(lowest vertex {low:+.3f} m from it, tol {tol} m)"
            )
        raise ValueError(
            "no admissible pivot edge: " + "; ".join(f"edge {i}: {report[i][1]}" for i in ground)
        )
    return max(screws, key=lambda s: s.base_distance)
