"""Footprints on the table: the convex outline of an object seen from above, and the gap between
two outlines.

The sampler keeps objects apart by the gap between their footprints (not by circles around them,
which keep long objects much further apart than needed), and scene files are checked with the
same rule.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial import ConvexHull

from reorient.geometry.objects import ObjectSpec, object_box


def footprint(obj: ObjectSpec, X_WO: npt.ArrayLike) -> np.ndarray:
    """The object's outline on the table: the convex hull of its planning box's vertices
    projected on the xy plane, counter-clockwise, shape (k, 2) [m]."""
    xy = object_box(obj, X_WO).vertices[:, :2]
    return xy[ConvexHull(xy).vertices]


def rectangle(x: tuple[float, float], y: tuple[float, float]) -> np.ndarray:
    """The axis-aligned rectangle ``x[0]..x[1]`` by ``y[0]..y[1]``, counter-clockwise, (4, 2)."""
    return np.array([[x[0], y[0]], [x[1], y[0]], [x[1], y[1]], [x[0], y[1]]], dtype=float)


def _sat_depth(P: np.ndarray, Q: np.ndarray) -> float:
    """The separating axis test of two convex polygons (counter-clockwise vertices): the least,
    over both polygons' edge normals, of the shorter shift along the normal that parts them [m];
    negative when some axis separates them (by that much along it), 0 when they touch."""
    depth = np.inf
    for poly in (P, Q):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for CCW
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        p, q = P @ normals.T, Q @ normals.T  # (k, edges) projections
        overlap = np.minimum(p.max(axis=0) - q.min(axis=0), q.max(axis=0) - p.min(axis=0))
        depth = min(depth, float(overlap.min()))
    return depth


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points ``p`` (k, 2) to the segment ``a b``."""
    ab = b - a
    t = np.clip((p - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)


def polygon_gap(P: npt.ArrayLike, Q: npt.ArrayLike) -> float:
    """Smallest distance between two convex polygons (counter-clockwise vertices, (k, 2)) [m];
    0 when they touch or overlap."""
    P, Q = np.asarray(P, dtype=float), np.asarray(Q, dtype=float)
    if _sat_depth(P, Q) >= 0.0:  # touching or overlapping
        return 0.0
    gaps = [
        _point_segment(pts, a, b).min()
        for pts, poly in ((P, Q), (Q, P))
        for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True)
    ]
    return float(min(gaps))


def polygon_overlap(P: npt.ArrayLike, Q: npt.ArrayLike) -> float:
    """How deep two convex polygons (counter-clockwise vertices, (k, 2)) overlap [m]: the least
    shift along one of their edges' normals that parts them (the separating axis theorem); 0
    when they touch or are apart (then :func:`polygon_gap` says how far)."""
    return max(0.0, _sat_depth(np.asarray(P, dtype=float), np.asarray(Q, dtype=float)))


def inside(P: npt.ArrayLike, x: tuple[float, float], y: tuple[float, float]) -> bool:
    """Whether every vertex of the polygon ``P`` (k, 2) lies in the rectangle ``x`` by ``y``."""
    P = np.asarray(P, dtype=float)
    return bool(
        np.all((P[:, 0] >= x[0]) & (P[:, 0] <= x[1]) & (P[:, 1] >= y[0]) & (P[:, 1] <= y[1]))
    )
