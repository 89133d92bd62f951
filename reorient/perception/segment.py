"""Points above the table, and their split into objects: without simulator labels, or from the
renderer's segmentation image (privileged, for ablations).

:func:`remove_table` keeps the points above the table top within a height band (the band's top
drops the arm above the workspace); :func:`cluster_points` splits them into objects by the
connected components of a grid of 10 mm cells on the table plane (8-neighbourhood): objects lie
on the table, never on each other, and the sampler keeps their footprints 20 mm apart (two
cells). The grid is on the table plane, not in 3-D, because an object's sides and top project into
its own footprint: in 3-D voxels, the steep side of a tall object seen obliquely is sampled too
sparsely to connect to its top, and one object fell apart into two clusters.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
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
    """The points split into clusters connected on the table plane (see the module docstring),
    largest first; clusters of fewer than ``min_points`` points are dropped."""
    if len(points) == 0:
        return []
    xy = points[:, :2]
    idx = np.floor((xy - xy.min(axis=0)) / voxel).astype(int)
    grid = np.zeros(idx.max(axis=0) + 1, dtype=bool)
    grid[tuple(idx.T)] = True
    labels, n = ndimage.label(grid, structure=np.ones((3, 3), dtype=bool))
    point_label = labels[tuple(idx.T)]
    clusters = [points[point_label == k] for k in range(1, n + 1)]
    clusters = [c for c in clusters if len(c) >= min_points]
    return sorted(clusters, key=len, reverse=True)


def render_labels(
    renderer: mujoco.Renderer, data: mujoco.MjData, camera: str, body_ids: Sequence[int]
) -> np.ndarray:
    """The privileged segmenter: the renderer's segmentation image, per pixel the index into
    ``body_ids`` of the body its geom belongs to, -1 for anything else (for ablations: a real
    robot has no such image), (height, width)."""
    renderer.enable_segmentation_rendering()
    renderer.update_scene(data, camera=camera)
    seg = np.array(renderer.render())
    renderer.disable_segmentation_rendering()
    geom, kind = seg[..., 0], seg[..., 1]
    model = renderer.model
    # Geom id -> index into body_ids (-1: none), looked up for the whole image at once.
    lut = np.full(model.nbody, -1, dtype=int)
    lut[np.asarray(body_ids, dtype=int)] = np.arange(len(body_ids))
    geom_label = lut[model.geom_bodyid]
    # An int, not the enum: comparing an array with the enum goes through Python per pixel.
    is_geom = (kind == int(mujoco.mjtObj.mjOBJ_GEOM)) & (geom >= 0) & (geom < model.ngeom)
    out = np.full(geom.shape, -1, dtype=int)
    out[is_geom] = geom_label[geom[is_geom]]
    return out
