"""Points above the table, and their split into objects: without simulator labels, or from the
renderer's segmentation image (privileged, for ablations).

:func:`remove_table` keeps the points above the table top within a height band (the band's bottom
is set by the noise measured on the table itself, :func:`table_tolerance`; its top drops the arm
above the workspace); :func:`cluster_points` splits them into objects by Euclidean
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

#: Points this close to the table top always belong to it [m] (the table's own noise can raise
#: the band: :func:`table_tolerance`).
TABLE_TOL = 0.004
#: The band above the table top is this many standard deviations of the table's measured noise:
#: 0.3% of the table's pixels then lie above it (measured at 1 and 3 mm noise at 1 m: Gaussian
#: tails, widened by the 1 mm quantisation), scattered, so the density test drops them. A fixed
#: 4 mm let 1% of them through at 1 mm noise and 22% at 3 mm, where they joined the objects and
#: spread their boxes.
TABLE_SIGMAS = 3.0
#: The table's noise is measured on the points this far below its top [m]: nothing real is
#: there (farther down is the floor beyond the table's edge).
NOISE_BAND = 0.05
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
#: A segment is split into two objects at a height only if each part rises at least this far
#: above it [m] (its 90th-percentile height; and at least the table band, which grows with the
#: noise): the objects are convex, so one object never shows two such peaks seen from above.
SPLIT_DEPTH = 0.010
#: The heights tried when splitting, and the steps in which the rest of the segment is
#: assigned to the parts below the split [m].
SPLIT_STEP = 0.002


def table_tolerance(points: np.ndarray, table_z: float) -> float:
    """The height above the table top below which points are the table's [m]: ``TABLE_SIGMAS``
    standard deviations of the depth noise measured on the table itself, at least ``TABLE_TOL``.

    The standard deviation is the root mean square of the heights of the points less than
    ``NOISE_BAND`` below the table top: nothing real lies there, so they are the lower half of the
    table's noise, and for noise symmetric about the top their mean square is its variance. The
    objects, all above the table, do not bias it, and no sensor model is needed.
    """
    z = points[:, 2] - table_z
    below = z[(z < 0.0) & (z > -NOISE_BAND)]
    if len(below) == 0:
        return TABLE_TOL
    return max(TABLE_TOL, TABLE_SIGMAS * float(np.sqrt(np.mean(below**2))))


def remove_table(
    points: np.ndarray,
    table_z: float,
    tol: float | None = None,
    z_max: float = OBJECT_Z_MAX,
    base_radius: float = BASE_RADIUS,
) -> np.ndarray:
    """The points between ``tol`` and ``z_max`` above the table top and farther than
    ``base_radius`` from the robot base's vertical axis (its link 0 and 1), (m, 3). ``tol``
    None: measured from ``points`` (:func:`table_tolerance`)."""
    if tol is None:
        tol = table_tolerance(points, table_z)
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
    return [points[i] for i in _cluster_indices(points, radius, min_points)]


def _cluster_indices(
    points: np.ndarray, radius: float = CLUSTER_RADIUS, min_points: int = MIN_POINTS
) -> list[np.ndarray]:
    """The indices into ``points`` of each of :func:`cluster_points`' clusters."""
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
    clusters = [core[labels == k] for k in range(n)]
    clusters = [c for c in clusters if len(c) >= min_points]
    return sorted(clusters, key=len, reverse=True)


def split_touching(
    clusters: list[np.ndarray], n_objects: int, table_z: float, tol: float = TABLE_TOL
) -> list[np.ndarray]:
    """The clusters, with segments that hold two touching objects split, until there are
    ``n_objects`` or no segment splits (largest first).

    Objects that touch (a rolled bottle against a cylinder) form one cluster on the table plane,
    but each has its own peak seen from above: the points above a height ``h``, connected in 3-D
    (``CLUSTER_RADIUS``), fall apart into one part per object. In 3-D one object can fall apart
    too (the side of a tall box seen obliquely is sampled in rows farther apart than the radius),
    so a part counts only if it is a peak: its highest points have no higher point of another
    part above them on the table plane (within ``CLUSTER_RADIUS``, by more than the noise band
    ``tol``); a row of a side always has the next row or the top above it. A segment splits at
    the lowest ``h`` (in ``SPLIT_STEP``) with two peaks that both rise ``SPLIT_DEPTH`` above it,
    and the segment with the deepest such split splits first. The points below and between the
    peaks are then flooded in, step by step downward, each to the part of its nearest point
    already assigned (in 3-D: the side of the lower object, not the top of the taller one
    beside it).
    """
    out = sorted(clusters, key=len, reverse=True)
    while len(out) < n_objects:
        best: tuple[float, int, list[np.ndarray]] | None = None
        for k, c in enumerate(out):
            found = _split(c, table_z, tol)
            if found is not None and (best is None or found[0] > best[0]):
                best = (found[0], k, found[1])
        if best is None:
            break
        _, k, parts = best
        out = sorted([*out[:k], *parts, *out[k + 1 :]], key=len, reverse=True)
    return out


def _split(points: np.ndarray, table_z: float, tol: float) -> tuple[float, list[np.ndarray]] | None:
    """The depth and the two parts of the lowest split of one segment (see
    :func:`split_touching`), or None."""
    z = points[:, 2] - table_z
    depth = max(SPLIT_DEPTH, tol)
    plane = cKDTree(points[:, :2])
    for h in np.arange(tol, np.percentile(z, 90) - depth, SPLIT_STEP):
        above = np.flatnonzero(z > h)
        owner = np.full(len(points), -1)
        parts = _components_3d(points[above])
        for i, p in enumerate(parts):
            owner[above[p]] = i
        peaks = []
        for i, p in enumerate(parts):
            idx = above[p]
            top = idx[z[idx] >= np.percentile(z[idx], 90)]
            if _is_peak(top, i, owner, z, plane, tol):
                peaks.append((np.percentile(z[idx], 90) - h, idx))
        peaks.sort(key=lambda t: len(t[1]), reverse=True)
        if len(peaks) >= 2 and min(peaks[0][0], peaks[1][0]) >= depth:
            seeds = [peaks[0][1], peaks[1][1]]
            return float(min(peaks[0][0], peaks[1][0])), [points[i] for i in _flood(points, seeds)]
    return None


def _components_3d(points: np.ndarray) -> list[np.ndarray]:
    """Indices of the connected components of ``points`` within ``CLUSTER_RADIUS`` in 3-D with at
    least ``MIN_POINTS`` points, largest first."""
    pairs = cKDTree(points).query_pairs(CLUSTER_RADIUS, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (n, n))
    k, labels = connected_components(graph, directed=False)
    parts = [np.flatnonzero(labels == i) for i in range(k)]
    return sorted([p for p in parts if len(p) >= MIN_POINTS], key=len, reverse=True)


def _is_peak(
    top: np.ndarray, part: int, owner: np.ndarray, z: np.ndarray, plane: cKDTree, tol: float
) -> bool:
    """Whether most of a part's highest points (indices ``top``) have no point of another part
    higher by more than ``tol`` within ``CLUSTER_RADIUS`` on the table plane."""
    dominated = 0
    for i, near in zip(top, plane.query_ball_point(plane.data[top], CLUSTER_RADIUS), strict=True):
        near = np.asarray(near)
        other = near[(owner[near] != part) & (owner[near] >= 0)]
        dominated += bool((z[other] > z[i] + tol).any())
    return dominated < 0.5 * len(top)


def _flood(points: np.ndarray, seeds: list[np.ndarray]) -> list[np.ndarray]:
    """Indices of every point of ``points``, assigned to the parts grown from ``seeds`` (indices
    of the parts above the split): from the top down in ``SPLIT_STEP``, each point to the part of
    its nearest point already assigned."""
    owner = np.full(len(points), -1)
    for i, s in enumerate(seeds):
        owner[s] = i
    z = points[:, 2]
    top = z[owner < 0].max(initial=-np.inf)
    while (owner < 0).any():
        band = np.flatnonzero((owner < 0) & (z > top - SPLIT_STEP))
        top -= SPLIT_STEP
        if len(band) == 0:
            continue
        known = np.flatnonzero(owner >= 0)
        _, nearest = cKDTree(points[known]).query(points[band])
        owner[band] = owner[known[nearest]]
    return [np.flatnonzero(owner == i) for i in range(len(seeds))]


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
