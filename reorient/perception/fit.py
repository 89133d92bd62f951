"""Object boxes from points: a gravity-aligned box (a minimum-area rectangle on the table plane,
the height from the highest points), robust to depth noise where a minimum-volume box is not.

On a synthetic 20 x 5 x 5 cm box seen from 0.6 m at 160 x 120 px, a minimum-volume box fitted to
the points is exact without noise but its 90th-percentile extent error reaches 20 mm at 1 mm
depth noise: noise on the top face tilts it. Objects lie on the table, so their box has a vertical
axis: only the rectangle in the table plane (2-D, rotating calipers over the hull's edges) and the
height are left to estimate, each with percentile trimming of the outliers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

#: Percent of the points trimmed at each end of each extent (noise and stray pixels).
TRIM_PERCENT = 1.0


@dataclass(frozen=True)
class EstimatedBox:
    """A box standing on the table.

    Attributes:
        center: Its centre in world [m], (3,).
        yaw: Heading of its longer horizontal side from world x, in [0, pi) [rad].
        extents: Longer horizontal side, shorter horizontal side, height [m], (3,).
        points: How many points it was fitted to.
    """

    center: np.ndarray
    yaw: float
    extents: np.ndarray
    points: int

    @property
    def X_WB(self) -> np.ndarray:
        """The box frame in world (x along the longer side, z up), (4, 4)."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        X = np.eye(4)
        X[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        X[:3, 3] = self.center
        return X


def gravity_aligned_box(
    points: np.ndarray, table_z: float, trim: float = TRIM_PERCENT
) -> EstimatedBox:
    """Fit a box standing on the table at ``table_z`` to an object's points (n, 3) [m].

    The rectangle: for each edge direction of the convex hull of the points' table-plane
    projection, the extents between the ``trim`` and ``100 - trim`` percentiles along it and
    across it; the one of least area wins. The height: the ``100 - trim`` percentile of the
    points' heights above the table.

    Raises:
        ValueError: With fewer than 3 points, or points that do not span an area on the table.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        raise ValueError(f"a box needs at least 3 points, got {len(pts)}")
    xy = pts[:, :2]
    try:
        hull = ConvexHull(xy)
    except Exception as err:  # collinear: seen edge-on
        raise ValueError(f"the points span no area on the table ({err})") from None
    corners = xy[hull.vertices]
    edges = np.diff(np.vstack([corners, corners[:1]]), axis=0)
    best = None
    for angle in np.unique(np.round(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2), 9)):
        c, s = np.cos(angle), np.sin(angle)
        local = xy @ np.array([[c, -s], [s, c]])  # coordinates along (c, s) and (-s, c)
        lo = np.percentile(local, trim, axis=0)
        hi = np.percentile(local, 100.0 - trim, axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0]:
            best = (area, angle, lo, hi)
    assert best is not None
    _, angle, lo, hi = best
    size = hi - lo
    mid = 0.5 * (lo + hi)
    c, s = np.cos(angle), np.sin(angle)
    center_xy = mid[0] * np.array([c, s]) + mid[1] * np.array([-s, c])
    if size[1] > size[0]:  # the longer side first
        size, angle = size[::-1], angle + 0.5 * np.pi
    top = float(np.percentile(pts[:, 2], 100.0 - trim))
    height = top - table_z
    return EstimatedBox(
        center=np.array([*center_xy, table_z + 0.5 * height]),
        yaw=float(np.mod(angle, np.pi)),
        extents=np.array([size[0], size[1], height]),
        points=len(pts),
    )
