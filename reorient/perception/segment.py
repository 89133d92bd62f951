"""Points above the table, and their split into objects without simulator labels.

:func:`remove_table` keeps the points above the table top within a height band (the band's top
drops the arm above the workspace); :func:`cluster_points` splits them into objects by the
connected components of a voxel grid (26-neighbourhood), so two objects are apart when no voxel
chain joins them (the sampler keeps footprints 20 mm apart: two voxels of 10 mm).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

#: Points this close to the table top belong to it [m].
TABLE_TOL = 0.004
#: Points higher than this above the table are not objects (the arm) [m].
OBJECT_Z_MAX = 0.30
#: Points this close to the robot base's axis are the robot's [m] (object centres are at least
#: 0.30 m away).
BASE_RADIUS = 0.20
#: Voxel side of the geometric segmenter [m].
VOXEL = 0.01
#: Clusters with fewer points are noise.
MIN_POINTS = 30


def remove_table(
    points: np.ndarray,
    table_z: float,
    tol: float = TABLE_TOL,
    z_max: float = OBJECT_Z_MAX,
    base_radius: float = BASE_RADIUS,
) -> np.ndarray:
    """The points between ``tol`` and ``z_max`` above the table top and farther than
    ``base_radius`` from the robot base's vertical axis (its link 0 and 1), (m, 3)."""
    z = points[:, 2] - table_z
    r = np.hypot(points[:, 0], points[:, 1])
    return points[(z > tol) & (z < z_max) & (r > base_radius)]


def cluster_points(
    points: np.ndarray, voxel: float = VOXEL, min_points: int = MIN_POINTS
) -> list[np.ndarray]:
    """The points split into connected clusters, largest first; clusters of fewer than
    ``min_points`` points are dropped."""
    if len(points) == 0:
        return []
    idx = np.floor((points - points.min(axis=0)) / voxel).astype(int)
    grid = np.zeros(idx.max(axis=0) + 1, dtype=bool)
    grid[tuple(idx.T)] = True
    labels, n = ndimage.label(grid, structure=np.ones((3, 3, 3), dtype=bool))
    point_label = labels[tuple(idx.T)]
    clusters = [points[point_label == k] for k in range(1, n + 1)]
    clusters = [c for c in clusters if len(c) >= min_points]
    return sorted(clusters, key=len, reverse=True)
