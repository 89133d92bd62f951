"""An object with no model, from what the cameras see: its visible hull, and the model built from
it the way every object's is (resting poses, pivot graph, the goal).

A camera sees the side of an object that faces it; behind that, down to the table, anything could
be. The visible hull is the convex hull of the seen points and of the points where their view
rays, continued past them, meet the table: the part of a convex object that no ray reached lies
in that shadow, so the hull holds the whole object (a concave one's hull is its convex hull's,
as for every object's resting poses here). Seen from one camera overhead, the shadow stretches
away from it by the object's height times the ray's slope (a third of the height half a metre
off the camera's axis); a look from straight above (the wrist camera's second look) shrinks it.

From the hull, :func:`hull_model` makes the model an object of a known kind has
(:class:`reorient.geometry.mesh_object.ObjectModel`): the mesh in a body frame at its box centre,
its resting poses and pivot graph (:mod:`reorient.geometry.stable`), and as its up axis the one
that points up when it rests on its tallest resting pose: standing an unknown object up is
putting it on the face that makes it tallest. The planner does not use it yet (an unknown object
in a scene, ``--objects unknown:<kind>``, is issue 28's next step).
"""

from __future__ import annotations

import numpy as np
import trimesh

from reorient.geometry.mesh_object import ObjectModel
from reorient.geometry.objects import PRIMITIVE_DENSITY
from reorient.geometry.stable import stable_poses

#: Rays closer to horizontal than this [rad of elevation] are not continued to the table (a ray
#: grazing the table would put its shadow metres away).
MIN_RAY_DROP = np.radians(10.0)


def visible_hull(points: np.ndarray, eyes: np.ndarray, table_z: float) -> trimesh.Trimesh:
    """The visible hull (see the module docstring) of an object's seen ``points`` (n, 3) [m],
    each seen from its camera at ``eyes`` ((3,), or (n, 3): per point), on a table at
    ``table_z``, as a watertight convex mesh in world.

    Raises:
        ValueError: With fewer than 4 points, or points that span no volume with their shadow.
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) < 4:
        raise ValueError(f"a visible hull needs at least 4 points, got {len(pts)}")
    eye = np.broadcast_to(np.asarray(eyes, dtype=float), pts.shape)
    ray = pts - eye
    down = -ray[:, 2] / np.linalg.norm(ray, axis=1) > np.sin(MIN_RAY_DROP)
    t = (table_z - eye[down, 2]) / ray[down, 2]
    floor = eye[down] + t[:, None] * ray[down]
    verts = np.vstack([pts, floor])
    verts[:, 2] = np.maximum(verts[:, 2], table_z)  # noise below the table top
    hull = trimesh.convex.convex_hull(verts)
    if not hull.is_volume:
        raise ValueError("the seen points and their shadow span no volume")
    return hull


def hull_model(hull: trimesh.Trimesh, kind: str = "unknown") -> tuple[ObjectModel, np.ndarray]:
    """The model of an object whose shape is ``hull`` (world frame), and its pose ``X_WO``
    (4, 4): the body frame at the centre of the hull's axis-aligned box, axes along the world's;
    the up axis the one that points up on its tallest resting pose; uniform density, that of
    the primitives (``PRIMITIVE_DENSITY``)."""
    X_WO = np.eye(4)
    X_WO[:3, 3] = 0.5 * (hull.bounds[0] + hull.bounds[1])
    mesh = hull.copy()
    mesh.apply_translation(-X_WO[:3, 3])
    poses = stable_poses(mesh)
    verts = np.asarray(mesh.vertices)
    # Resting on a face with outward normal n, the object's height is its extent along n.
    tallest = max(poses, key=lambda p: float(np.ptp(verts @ p.normal_O)))
    up = -tallest.normal_O / np.linalg.norm(tallest.normal_O)
    return ObjectModel(kind, mesh, PRIMITIVE_DENSITY * float(mesh.volume), up[None]), X_WO
