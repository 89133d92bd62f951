"""Points above the table, and their split into objects: without simulator labels, or from the
renderer's segmentation image (privileged, for ablations).

:func:`remove_table` keeps the points above the table top within a height band (the band's top
drops the arm above the workspace); :func:`cluster_points` splits them into objects by Euclidean
clustering on the table plane, with a density test against noise (DBSCAN's core points): objects
lie on the table, never on each other, and the sampler keeps their footprints 20 mm apart. On the
table plane, not in 3-D, because an object's sides and top project into its own footprint: in 3-D
(voxels), the steep side of a tall object seen obliquely is sampled too sparsely to connect to
its top, and one object fell apart into two clusters. A grid of 10 mm cells on the plane joined
objects 20 mm apart along a diagonal.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

#: Points this close to the table top belong to it [m].
TABLE_TOL = 0.004
#: Points higher than this above the table are not objects (the arm) [m].
OBJECT_Z_MAX = 0.30
#: Points this close to the robot base's axis are the robot's [m] (object centres are at least
#: 0.30 m away).
BASE_RADIUS = 0.20
#: Neighbourhood radius of the geometric segmenter on the table plane [m]: well under the 20 mm
#: the sampler keeps between objects, well over the 3.3 mm between pixels on the table.
CLUSTER_RADIUS = 0.008
#: A point with fewer neighbours within ``CLUSTER_RADIUS`` is noise, never a bridge: table
#: pixels that the depth noise lifts above ``TABLE_TOL`` (2.5% of them at 1 mm noise at 1 m, 2 mm
#: at the table) lie scattered, and chained two objects 20 mm apart into one (a cuboid and a bottle
#: seen as one 280 x 141 mm box); a point on an object has about twenty.
MIN_NEIGHBOURS = 4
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
    points: np.ndarray, radius: float = CLUSTER_RADIUS, min_points: int = MIN_POINTS
) -> list[np.ndarray]:
    """The points split into objects (see the module docstring), largest first: the connected
    components of the core points (at least ``MIN_NEIGHBOURS`` others within ``radius`` on the
    table plane) joined when within ``radius`` of each other; points that are not core are
    dropped, and so are clusters of fewer than ``min_points`` points."""
    if len(points) == 0:
        return []
    xy = points[:, :2]
    near = cKDTree(xy).query_ball_point(xy, radius, return_length=True)
    core = np.flatnonzero(near > MIN_NEIGHBOURS)  # the point itself counts
    if len(core) == 0:
        return []
    pairs = cKDTree(xy[core]).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (len(core), len(core)))
    n, labels = connected_components(graph, directed=False)
    clusters = [points[core[labels == k]] for k in range(n)]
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
