"""A known object's pose from its points: the vendored mesh registered to the cloud with
trimesh's ICP, started from the gravity-aligned box, which gives the lying object's long axis but
not which end is which nor which side is down.

The bottle lies with its cap axis (body +z) horizontal along the box's longer side: the start
poses are the two directions of that axis times ``ROLLS`` turns about it (the side it lies on),
each set on the table (lowest point on it) at the box's centre; the registration with the least
mean distance wins. Given the camera's position, each start is registered to the model's surface
that faces the camera only.

The one-sided view leaves the registration free to slide along the bottle (1-2 cm with the whole
model: ``tests/test_perception.py``); the cap's direction and the side it lies on are what it is
good for. :func:`refine_position` then places the mesh in the table plane against its seen side
(``tests/test_perceive.py``: within 6 mm).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.perception.fit import EstimatedBox

#: Turns about the lying axis tried as start poses (the bottle lies on one of four sides). With 4
#: starts, 20 iterations and 300 points the cap's direction was within 2.4 deg (95th percentile)
#: on 30 random bottles at 1 mm noise, in 122 ms (median) against 341 ms with 8, 50 and 600.
ROLLS = 4
#: Points used for the registration (a random subset of the cloud).
ICP_POINTS = 300
#: ICP iterations per start pose.
ICP_ITERATIONS = 20
#: Iterations of the position refinement (:func:`refine_position`).
POSITION_ITERATIONS = 15
#: Points on the model's surface registered to.
MODEL_POINTS = 20_000


@dataclass(frozen=True)
class Registration:
    """The estimated pose ``X_WO`` of a known object, (4, 4), and its mean point distance [m]."""

    X_WO: np.ndarray
    cost: float


def register_mesh(
    points: np.ndarray,
    mesh: trimesh.Trimesh,
    spec: ObjectSpec,
    box: EstimatedBox,
    table_z: float,
    rng: np.random.Generator | None = None,
    camera: np.ndarray | None = None,
) -> Registration:
    """The pose of ``mesh`` (in its body frame) that best explains ``points`` (n, 3) [m], started
    from ``box`` (see the module docstring). With ``camera`` (its position in world, (3,)), each
    start is registered to the model's surface that faces the camera at that start only: the
    hidden side has no points to match and, registered to, pulls the model off them."""
    rng = rng or np.random.default_rng(0)
    pts = (
        points if len(points) <= ICP_POINTS else points[rng.choice(len(points), ICP_POINTS, False)]
    )
    # Registered to points on the mesh's surface (a KD-tree: trimesh's point-to-surface query
    # needs rtree), evenly spread, so that the scan's dense and sparse regions weigh alike.
    model_points, normals = _surface_samples(mesh)
    along = np.array([np.cos(box.yaw), np.sin(box.yaw), 0.0])
    best: Registration | None = None
    for sign in (1.0, -1.0):
        # Body +z along the box's longer side (this way or the other), then turned about it.
        tip = Rotation.align_vectors(sign * along[None], [[0.0, 0.0, 1.0]])[0].as_matrix()
        for k in range(ROLLS):
            R = Rotation.from_rotvec(sign * along * 2 * np.pi * k / ROLLS).as_matrix() @ tip
            X0 = resting_pose_on_table(spec, R, box.center[:2], table_z)
            target = model_points
            if camera is not None:
                p_W = model_points @ R.T + X0[:3, 3]
                target = model_points[((normals @ R.T) * (camera - p_W)).sum(1) > 0.0]
            # trimesh registers points to the mesh: X moves the points into the mesh frame.
            X, _, cost = trimesh.registration.icp(
                pts,
                target,
                initial=np.linalg.inv(X0),
                max_iterations=ICP_ITERATIONS,
                reflection=False,
                scale=False,
            )
            if best is None or cost < best.cost:
                best = Registration(np.linalg.inv(X), float(cost))
    assert best is not None
    return best


@cache
def _surface_samples(mesh: trimesh.Trimesh, n: int = MODEL_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points spread evenly over the mesh's surface and their outward normals, (n, 3) each,
    the same every call (sampled once per mesh and process: about 0.1 s for the bottle)."""
    points, faces = trimesh.sample.sample_surface_even(mesh, n, seed=0)
    return np.asarray(points), np.asarray(mesh.face_normals[faces])


def refine_position(
    points: np.ndarray,
    mesh: trimesh.Trimesh,
    X_WO: np.ndarray,
    camera: np.ndarray,
    iterations: int = POSITION_ITERATIONS,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """``X_WO`` moved in the table plane so that the mesh's surface seen from ``camera`` (world
    position, (3,)) fits ``points`` best: its orientation and height kept, (4, 4).

    ICP with the whole model slides along a one-sided view (the model's hidden side pulls it);
    matching only the model points whose normals face the camera does not. Each iteration moves
    the pose by the mean horizontal offset from the points to their nearest seen model points.
    """
    rng = rng or np.random.default_rng(0)
    pts = (
        points if len(points) <= ICP_POINTS else points[rng.choice(len(points), ICP_POINTS, False)]
    )
    model, normals = _surface_samples(mesh)
    X = np.array(X_WO, dtype=float)
    p_W = model @ X[:3, :3].T + X[:3, 3]
    seen = (normals @ X[:3, :3].T * (camera - p_W)).sum(1) > 0.0
    local = model[seen]
    tree = cKDTree(local @ X[:3, :3].T)  # orientation fixed: only the offset changes
    for _ in range(iterations):
        _, idx = tree.query(pts - X[:3, 3])
        step = (local[idx] @ X[:3, :3].T + X[:3, 3] - pts).mean(axis=0)
        X[:2, 3] -= step[:2]
        if np.linalg.norm(step[:2]) < 1e-4:
            break
    return X
