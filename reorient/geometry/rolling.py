"""An object rolling on the table without slip while it turns about a horizontal axis.

A box turns about its edge; an object with a rounded base (the bottle's rim) rolls over it, and
its lowest point moves along the table as it turns. :func:`rolling_contact` finds the sequence of
contact points from the object's points seen along the axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

_Z = np.array([0.0, 0.0, 1.0])


def rotation_about(u: npt.ArrayLike, theta: float) -> np.ndarray:
    """Rotation by ``theta`` [rad] about the unit axis ``u``, shape (3, 3)."""
    return Rotation.from_rotvec(theta * np.asarray(u, dtype=float)).as_matrix()


def turn_about(point: np.ndarray, u: np.ndarray, theta: float) -> np.ndarray:
    """Rotation by ``theta`` [rad] about the line through ``point`` along ``u``, shape (4, 4)."""
    T = np.eye(4)
    T[:3, :3] = rotation_about(u, theta)
    T[:3, 3] = point - T[:3, :3] @ point
    return T


@dataclass(frozen=True, eq=False)
class RollingContact:
    """An object rolling without slip on the table while it turns about the horizontal ``u``.

    Seen along ``u`` the object is a convex polygon (the hull of its points); turning it by
    ``phi`` about ``u`` while its lowest point stays on the table and does not slide rolls that
    polygon over its vertices, each one the pivot until the next touches the table:

    .. math:: D(\\phi) = T(p_k, \\phi - \\phi_k)\\, D(\\phi_k), \\qquad
        \\phi_k \\le \\phi < \\phi_{k+1}

    with :math:`T(p, \\alpha)` the rotation by :math:`\\alpha` about the line through the contact
    point :math:`p_k` along ``u``. A box rolls about its edge until the next face lands, so for
    it this is the plain pivot; the bottle's base rim is rounded (about 8 mm radius in the scan),
    and rolling over it moves the bottle by several millimetres against a pivot about its box edge.

    Attributes:
        u: Unit axis of the rotation, horizontal, shape (3,).
        theta: Total rotation [rad].
        breaks: Angle at which each contact starts, increasing from 0, shape (k,) [rad].
        pivots: Contact point on the table during each interval, shape (k, 3) [m].
        starts: Displacement at the start of each interval, ``D(breaks[j])``, shape (k, 4, 4).
    """

    u: np.ndarray
    theta: float
    breaks: np.ndarray
    pivots: np.ndarray
    starts: np.ndarray

    def displacement(self, phi: float) -> np.ndarray:
        """World displacement after rolling by ``phi`` [rad] (clipped to [0, theta]), (4, 4)."""
        phi = float(np.clip(phi, 0.0, self.theta))
        k = int(np.searchsorted(self.breaks, phi, side="right")) - 1
        return turn_about(self.pivots[k], self.u, phi - self.breaks[k]) @ self.starts[k]

    def axis_point(self, near: npt.ArrayLike) -> np.ndarray:
        """The point nearest ``near`` on the axis of the screw with the roll's net displacement.

        ``D(theta)`` turns by ``theta`` about ``u`` and translates perpendicular to it, so it is a
        pure rotation about a parallel line: the points ``r`` with ``(I - R) r = t``.
        """
        D = self.displacement(self.theta)
        r0 = np.asarray(near, dtype=float)
        A = np.eye(3) - D[:3, :3]
        return r0 + np.linalg.lstsq(A, D[:3, 3] - A @ r0, rcond=None)[0]


def rolling_contact(
    points_W: npt.ArrayLike, u: npt.ArrayLike, theta: float, tol: float = 1e-6
) -> RollingContact:
    """Roll the convex hull of ``points_W`` on the plane of its lowest point by ``theta`` about
    ``u`` (see :class:`RollingContact`).

    In the plane perpendicular to ``u``, with ``h = u x z``, a point at ``(x, y)`` (along ``h``
    and up) turns to ``(x cos a + y sin a, y cos a - x sin a)``, so points on the ``-h`` side of
    the contact rise and the object lifts over its ``+h`` end. The first contact is the lowest
    hull vertex farthest along ``+h``; a hull vertex ``(x, y)`` relative to it (``x > 0``) reaches
    the table after ``atan2(y, x)``, and the first to do so is the next contact.

    Args:
        points_W: Object points in world, shape (k, 3) [m].
        u: Horizontal rotation axis, shape (3,) (normalised here).
        theta: Total rotation [rad], positive.
        tol: Height difference below which hull vertices count as touching together [m].
    """
    u_in = np.asarray(u, dtype=float)
    u_W = u_in / np.linalg.norm(u_in)
    if abs(u_W[2]) > 1e-9:
        raise ValueError(f"rolling needs a horizontal axis, got u = {u_W}")
    h = np.cross(u_W, _Z)
    pts = np.asarray(points_W, dtype=float)
    xy = np.column_stack([pts @ h, pts @ _Z])
    hull = xy[ConvexHull(xy).vertices]
    along = float(pts[np.argmin(pts[:, 2])] @ u_W)  # contact points sit at this offset along u

    def to_world(v: np.ndarray) -> np.ndarray:
        return v[0] * h + v[1] * _Z + along * u_W

    low = hull[:, 1] <= hull[:, 1].min() + tol
    k = int(np.flatnonzero(low)[np.argmax(hull[low, 0])])
    done, D = 0.0, np.eye(4)
    breaks, pivots, starts = [], [], []
    while True:
        breaks.append(done)
        pivots.append(to_world(hull[k]))
        starts.append(D.copy())
        rel = hull - hull[k]
        ahead = rel[:, 0] > tol
        ahead[k] = False
        if not np.any(ahead) or done >= theta:
            break
        angles = np.arctan2(np.maximum(rel[ahead, 1], 0.0), rel[ahead, 0])
        step = float(angles.min())
        if done + step >= theta:
            break
        # Several vertices landing together: the object now lies on a side, pivot on its far end.
        landed = np.flatnonzero(ahead)[angles <= step + 1e-12]
        c, s_ = np.cos(step), np.sin(step)
        hull = hull[k] + rel @ np.array([[c, -s_], [s_, c]])
        D = turn_about(pivots[-1], u_W, step) @ D
        done += step
        k = int(landed[np.argmax(rel[landed, 0])])
    return RollingContact(u_W, float(theta), np.array(breaks), np.array(pivots), np.array(starts))
