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

#: Percent of the points trimmed at each end of each extent (noise and stray pixels), but no
#: more than ``TRIM_POINTS`` points: stray pixels come in counts, not in shares of the object, and
#: a share trimmed a share of each side off a dense cloud (the wrist camera's 10,000-20,000 points
#: of a box came out 2-3 mm short along its 100-200 mm length with 1%).
TRIM_PERCENT = 1.0
TRIM_POINTS = 10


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
    points: np.ndarray, table_z: float, trim: float = TRIM_PERCENT, pixel: float = 0.0
) -> EstimatedBox:
    """Fit a box standing on the table at ``table_z`` to an object's points (n, 3) [m].

    The rectangle: for each edge direction of the convex hull of the points' table-plane
    projection, the extents between the ``trim`` and ``100 - trim`` percentiles (``trim`` at most
    ``TRIM_POINTS`` points) along it and
    across it; the one of least area wins; ``pixel`` [m] is added to each side of it, half at each
    end (an edge correction for the pixels: see :data:`reorient.perception.perceive.EDGE_PIXELS`).
    The height: the top's height, the mode of the upper half of the points' heights
    (``top_height``), robust to the depth noise where a high percentile is not
    (at 1 mm noise at 1 m, the 99th percentile put a flat top 4 mm high at 1.4 m).

    Raises:
        ValueError: With fewer than 3 points, or points that do not span an area on the table.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        raise ValueError(f"a box needs at least 3 points, got {len(pts)}")
    trim = min(trim, 100.0 * TRIM_POINTS / len(pts))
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
    size = hi - lo + pixel
    mid = 0.5 * (lo + hi)
    c, s = np.cos(angle), np.sin(angle)
    center_xy = mid[0] * np.array([c, s]) + mid[1] * np.array([-s, c])
    if size[1] > size[0]:  # the longer side first
        size, angle = size[::-1], angle + 0.5 * np.pi
    height = top_height(pts[:, 2], trim) - table_z
    return EstimatedBox(
        center=np.array([*center_xy, table_z + 0.5 * height]),
        yaw=float(np.mod(angle, np.pi)),
        extents=np.array([size[0], size[1], height]),
        points=len(pts),
    )


#: Bin of the height histogram of :func:`top_height` [m].
TOP_BIN = 0.001
#: Fewer points than this: the top is the high percentile.
TOP_MIN_POINTS = 50


def top_height(z: np.ndarray, trim: float = TRIM_PERCENT) -> float:
    """The height of an object's top from its points' heights ``z`` [m]: the mode of the upper
    half (a histogram of ``TOP_BIN`` smoothed over three bins), where a flat top or the crest of
    a lying cylinder puts most points; the ``100 - trim`` percentile for fewer than
    ``TOP_MIN_POINTS`` points, or when the mode lies above it."""
    high = float(np.percentile(z, 100.0 - trim))
    upper = z[z >= np.median(z)]
    if len(upper) < TOP_MIN_POINTS or high - upper.min() < 2 * TOP_BIN:
        return high
    edges = np.arange(upper.min(), upper.max() + TOP_BIN, TOP_BIN)
    counts, edges = np.histogram(upper, bins=edges)
    smooth = np.convolve(counts, [0.25, 0.5, 0.25], mode="same")
    mode = float(0.5 * (edges[:-1] + edges[1:])[int(np.argmax(smooth))])
    return min(mode, high)
