"""A known object's pose from its points: its mesh registered to the cloud on one of its resting
poses, for every scanned kind (the bottle and the YCB scans) by the same rule.

An object at rest lies on one of its resting poses (:attr:`ObjectModel.graph`'s poses, from its
mesh), so its pose is that pose's face index, a turn about the vertical and a position in the table
plane: a discrete choice and three numbers, not six. :func:`register_mesh` tries the poses whose
height matches the points' (the top of an object on the table is seen well), each at the turns
that put its footprint's longer side along the points' box (two, or four for a squarish
footprint), and for each start runs a planar ICP (:func:`_planar_icp`: turn and shift in the table
plane, the height given by the pose) against the model's surface that faces the camera at that
start. The starts are ranked after a few iterations on a sparse model, the best few finished on
the dense one, and the pose whose surface explains the points best both ways wins (the points'
distance to the seen model, and the seen model's distance to the points, which tells a pose whose
seen side is larger than what the camera saw).

Why not free 6-DOF ICP (as before): a lying bottle registered with six degrees of freedom came
out rolled about its own axis by 11 deg at the median (off the side it lies on) and slid along
its axis on the one-sided view; on its resting poses neither can happen, and the same code serves
a box on its end, a can upside down and a bottle on its cap.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from reorient.geometry.mesh_object import ObjectModel, object_model
from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.geometry.stable import StablePose
from reorient.perception.fit import EstimatedBox

#: Observed points used for the registration (a random subset of the segment).
ICP_POINTS = 400
#: Points on the model's surface registered to (the dense model), and the sparse model's.
MODEL_POINTS = 8_000
COARSE_POINTS = 2_000
#: Iterations of the planar ICP on the sparse model (every start) and on the dense one (the best
#: ``FINISHED`` starts).
COARSE_ITERATIONS = 6
FINE_ITERATIONS = 20
FINISHED = 2
#: Iterations of the fit with the tilt free (:func:`_table_icp`) after the planar one, from the
#: best resting pose rolled by each of these about its longer side [deg]. The iterates circle
#: their least cost after about eight (the best is kept); twenty changed no belief's accuracy
#: (``scripts/perception_accuracy.py --initial stable``) and took 40 ms more per object.
TILT_ITERATIONS = 10
ROLL_STARTS_DEG = (-20.0, 0.0, 20.0)
#: A resting pose is tried if its height is within this of the points' box height [m] (at least
#: the two nearest are tried): the top is seen head-on, its height within 1-2 mm at 1 mm noise.
HEIGHT_TOL = 0.012
#: A footprint whose shorter side is at least this share of its longer one is also tried turned
#: by a quarter turn: its longer side is not clear from the points' box.
SQUARISH = 0.8
#: Distances above this count as this much in the registration cost [m] (outliers: a
#: neighbour's stray points, a side the other way seen or hidden).
TRUNCATE = 0.01
#: The model's surface seen at more than this from its normal is not expected in the cloud [deg]:
#: the sensor's grazing dropout (``DepthNoise.grazing_deg``). At 75 deg, the standing boxes' sides
#: facing the camera (seen at 70-80 deg) had no model to match and pulled the fit off.
GRAZING_DEG = 80.0
#: Nor is its surface lower than this over the table [m] (the table band removed with the table
#: is 3 mm or more).
ABOVE_TABLE = 0.005


@dataclass(frozen=True)
class Registration:
    """The estimated pose ``X_WO`` of a known object, (4, 4), the index of the resting pose it
    lies on (its model's ``graph.poses``) and its registration cost (mean truncated distance
    both ways [m])."""

    X_WO: np.ndarray
    cost: float
    pose_index: int = -1


def register_mesh(
    points: np.ndarray,
    spec: ObjectSpec,
    box: EstimatedBox,
    table_z: float,
    camera: np.ndarray,
    rng: np.random.Generator | None = None,
) -> Registration:
    """The resting pose of ``spec``'s mesh (see the module docstring) that best explains
    ``points`` (n, 3) [m], the segment whose gravity-aligned box is ``box``, as seen from
    ``camera`` (its position in world, (3,), or the positions of the cameras whose points were
    fused, (k, 3))."""
    rng = rng or np.random.default_rng(0)
    pts = points
    if len(points) > ICP_POINTS:
        pts = points[rng.choice(len(points), ICP_POINTS, replace=False)]
    model = object_model(spec)
    seen_tree = cKDTree(points)
    poses = _candidate_poses(model, box)
    starts = [start for pose in poses for start in _starts(model, pose, box, table_z)]
    coarse = _surface_samples(model, COARSE_POINTS)
    ranked = []
    for index, X0 in starts:
        X, cost = _planar_icp(pts, seen_tree, coarse, X0, camera, table_z, COARSE_ITERATIONS)
        ranked.append((cost, index, X))
    ranked.sort(key=lambda t: t[0])
    dense = _surface_samples(model, MODEL_POINTS)
    best: Registration | None = None
    for _, index, X0 in ranked[:FINISHED]:
        X, cost = _planar_icp(pts, seen_tree, dense, X0, camera, table_z, FINE_ITERATIONS)
        if best is None or cost < best.cost:
            best = Registration(X, cost, index)
    assert best is not None
    # Then the tilt free, from the best resting pose rolled about its longer horizontal side.
    along = _longer_side(model, best.X_WO)
    for roll in ROLL_STARTS_DEG:
        R = Rotation.from_rotvec(np.radians(roll) * along).as_matrix() @ best.X_WO[:3, :3]
        X0 = resting_pose_on_table(spec, R, best.X_WO[:2, 3], table_z)
        X, cost = _table_icp(pts, seen_tree, dense, X0, camera, spec, table_z)
        if cost < best.cost:
            best = Registration(X, cost, best.pose_index)
    return best


def _longer_side(model: ObjectModel, X: np.ndarray) -> np.ndarray:
    """The direction of the longer side of the model's footprint at pose ``X``, (3,)."""
    xy = (np.asarray(model.mesh.convex_hull.vertices) @ X[:3, :3].T)[:, :2]
    _, v = np.linalg.eigh(np.cov((xy - xy.mean(0)).T))
    return np.array([v[0, 1], v[1, 1], 0.0])


def _candidate_poses(model: ObjectModel, box: EstimatedBox) -> list[StablePose]:
    """The resting poses whose height is within ``HEIGHT_TOL`` of the box's (at least two)."""
    poses = model.graph.poses
    heights = np.array([np.ptp(_rested(model, p)[:, 2]) for p in poses])
    gap = np.abs(heights - box.extents[2])
    near = [p for p, g in zip(poses, gap, strict=True) if g <= HEIGHT_TOL]
    return near if len(near) >= 2 else [poses[k] for k in np.argsort(gap)[:2]]


def _rested(model: ObjectModel, pose: StablePose) -> np.ndarray:
    """The mesh's vertices turned onto ``pose`` (body origin at the world origin), (n, 3)."""
    return np.asarray(model.mesh.convex_hull.vertices) @ pose.R_WO.T


def _starts(
    model: ObjectModel, pose: StablePose, box: EstimatedBox, table_z: float
) -> list[tuple[int, np.ndarray]]:
    """Start poses on ``pose``: its footprint's longer side along the box's, either way (and
    turned by a quarter turn where the footprint is squarish), footprint centre on the box's,
    resting on the table."""
    V = _rested(model, pose)
    xy = V[:, :2]
    cov = np.cov((xy - xy.mean(0)).T)
    _, v = np.linalg.eigh(cov)  # eigenvalues ascending: the last vector is the longer side
    long_dir = v[:, 1]
    across = np.ptp(xy @ v, axis=0)
    quarter = across[0] >= SQUARISH * across[1]
    turns = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi) if quarter else (0.0, np.pi)
    base = box.yaw - np.arctan2(long_dir[1], long_dir[0])
    out = []
    for turn in turns:
        Rz = _rot_z(base + turn)
        R = Rz @ pose.R_WO
        W = V @ Rz.T
        centre = 0.5 * (W.min(0) + W.max(0))
        X = np.eye(4)
        X[:3, :3] = R
        X[:2, 3] = box.center[:2] - centre[:2]
        X[2, 3] = table_z - W[:, 2].min()
        out.append((pose.index, X))
    return out


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@cache
def _surface_samples(model: ObjectModel, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points spread evenly over the model's surface and their outward normals, (n, 3)
    each, in its body frame; the same every call (sampled once per model and process)."""
    points, faces = trimesh.sample.sample_surface_even(model.mesh, n, seed=0)
    return np.asarray(points), np.asarray(model.mesh.face_normals[faces])


def _two_way_cost(there: np.ndarray, back: np.ndarray) -> float:
    """The registration cost [m]: the mean distance from the points to the seen model plus the
    mean distance from the seen model to the points, each truncated at ``TRUNCATE`` (a query
    beyond it answers infinity)."""
    return float(np.minimum(there, TRUNCATE).mean() + np.minimum(back, TRUNCATE).mean())


def _seen(
    samples: tuple[np.ndarray, np.ndarray],
    X: np.ndarray,
    camera: np.ndarray,
    table_z: float,
    with_normals: bool = False,
) -> Any:
    """The model's surface points at pose ``X`` that a camera at ``camera`` ((3,), or (k, 3):
    any of several) can return, in world, (m, 3) (and their normals, with ``with_normals``):
    those facing it at less than ``GRAZING_DEG`` from their normal (the sensor drops the others,
    :class:`reorient.perception.depth.DepthNoise`) and higher than ``ABOVE_TABLE`` over the table
    (the table's removal takes those)."""
    P, N = samples
    p_W = P @ X[:3, :3].T + X[:3, 3]
    n_W = N @ X[:3, :3].T
    seen = np.zeros(len(P), dtype=bool)
    for eye in np.atleast_2d(camera):
        ray = eye - p_W
        cos = (n_W * ray).sum(1) / np.linalg.norm(ray, axis=1)
        seen |= cos > np.cos(np.radians(GRAZING_DEG))
    seen &= p_W[:, 2] > table_z + ABOVE_TABLE
    return (p_W[seen], n_W[seen]) if with_normals else p_W[seen]


def _table_icp(
    pts: np.ndarray,
    seen_tree: cKDTree,
    samples: tuple[np.ndarray, np.ndarray],
    X0: np.ndarray,
    camera: np.ndarray,
    spec: ObjectSpec,
    table_z: float,
    iterations: int = TILT_ITERATIONS,
) -> tuple[np.ndarray, float]:
    """``X0`` refined with every rotation free (point to plane: the linearised least squares
    step of a small turn and shift), set back on the table after each step (its lowest point on
    it), against the model's surface seen from ``camera`` at ``X0``, and its cost (as
    :func:`_planar_icp`'s).

    The simulated object rests where its collision parts hold it, which need not be a resting
    pose of its mesh: the mustard bottle lying on its side settles 17-22 deg from the nearest
    (on its rounded flank, between two of the mesh's flat faces); the resting pose found by the
    planar search, rolled (``ROLL_STARTS_DEG``), starts this fit. Point to point, 40 iterations
    still left the bottle 1-2 mm from the least cost along its axis."""
    target, normals = _seen(samples, X0, camera, table_z, with_normals=True)
    if len(target) < 3:
        return X0, 2.0 * TRUNCATE
    tree = cKDTree(target)
    X = X0.copy()
    best = (np.inf, X0)
    for _ in range(iterations):
        M = X @ np.linalg.inv(X0)  # the motion of the model so far
        d, idx = tree.query((pts - M[:3, 3]) @ M[:3, :3], distance_upper_bound=TRUNCATE)
        there = float(np.minimum(d, TRUNCATE).mean())
        if there < best[0]:
            best = (there, X)
        keep = np.isfinite(d)
        if keep.sum() < 6:
            break
        m = target[idx[keep]] @ M[:3, :3].T + M[:3, 3]
        n = normals[idx[keep]] @ M[:3, :3].T
        A = np.hstack([np.cross(m, n), n])
        x = np.linalg.lstsq(A, -((m - pts[keep]) * n).sum(1), rcond=None)[0]
        R = Rotation.from_rotvec(x[:3]).as_matrix()
        X = resting_pose_on_table(spec, R @ X[:3, :3], (R @ X[:3, 3] + x[3:])[:2], table_z)
        if np.linalg.norm(x) < 1e-5:
            break
    # The reseating after each step makes the iterates circle the least cost (by up to a degree
    # on a face that rests flat), so the best iterate is kept, not the last.
    X = best[1]
    M = X @ np.linalg.inv(X0)
    d = tree.query((pts - M[:3, 3]) @ M[:3, :3], distance_upper_bound=TRUNCATE)[0]
    back = seen_tree.query(target @ M[:3, :3].T + M[:3, 3], distance_upper_bound=TRUNCATE)[0]
    return X, _two_way_cost(d, back)


def _planar_icp(
    pts: np.ndarray,
    seen_tree: cKDTree,
    samples: tuple[np.ndarray, np.ndarray],
    X0: np.ndarray,
    camera: np.ndarray,
    table_z: float,
    iterations: int,
) -> tuple[np.ndarray, float]:
    """``X0`` turned about the vertical and shifted in the table plane to fit ``pts`` to the
    model's surface seen from ``camera`` at ``X0`` (:func:`_seen`; point to point, pairs farther
    than ``TRUNCATE`` dropped; the 2-D Kabsch step), (4, 4), and its cost: the mean truncated
    distance from ``pts`` to that surface plus the mean truncated distance from the surface to
    the observed points (``seen_tree``) [m]."""
    target = _seen(samples, X0, camera, table_z)
    if len(target) < 3:
        return X0, 2.0 * TRUNCATE
    tree = cKDTree(target)
    T = np.eye(3)  # the planar motion so far, applied to the model: x' = T (x, y, 1)
    for k in range(iterations + 1):
        # Move the points by the inverse motion into the start frame, and pair them there.
        Ri = T[:2, :2].T  # the inverse of the rigid motion T
        q = pts.copy()
        q[:, :2] = (pts[:, :2] - T[:2, 2]) @ Ri.T
        d, idx = tree.query(q, distance_upper_bound=TRUNCATE)
        keep = np.isfinite(d)
        if k == iterations or keep.sum() < 3:
            break
        m = target[idx[keep], :2] @ T[:2, :2].T + T[:2, 2]  # paired model points, now
        p = pts[keep, :2]
        mc, pc = m.mean(0), p.mean(0)
        H = (m - mc).T @ (p - pc)
        a = np.arctan2(H[0, 1] - H[1, 0], H[0, 0] + H[1, 1])
        R = _rot_z(a)[:2, :2]
        step = np.eye(3)
        step[:2, :2], step[:2, 2] = R, pc - R @ mc
        T = step @ T
        if abs(a) < 1e-5 and np.linalg.norm(step[:2, 2]) < 1e-5:
            break  # converged: the last pairing's distances stand
    X = X0.copy()  # the motion applied to the pose: rows x, y of its rotation and position
    X[:2, :3] = T[:2, :2] @ X0[:2, :3]
    X[:2, 3] = T[:2, :2] @ X0[:2, 3] + T[:2, 2]
    model_now = target.copy()
    model_now[:, :2] = target[:, :2] @ T[:2, :2].T + T[:2, 2]
    back = seen_tree.query(model_now, distance_upper_bound=TRUNCATE)[0]
    return X, _two_way_cost(d, back)
