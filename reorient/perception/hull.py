"""An object with no model, from what the cameras see: its visible hull, and the object the planner
believes in made from it the way every object's model is (resting poses, pivot graph, the goal).

A camera sees the side of an object that faces it; behind that, down to the table, anything could
be. The visible hull is the convex hull of the seen points, of the points where their view
rays, continued past them, meet the table, and of the points on the table straight below them:
the part of a convex object that no ray reached lies in that shadow, or below a side that the
camera saw so obliquely that the sensor returned nothing (a box's side seen at 83 deg from its
normal, a band 7 mm deep at its foot), so the hull holds the whole object (a concave one's hull
is its convex hull's, as for every object's resting poses here). Seen from one camera overhead,
the shadow stretches away from it by the object's height times the ray's slope (a third of the
height half a metre off the camera's axis). Each camera's hull holds the object, so their
intersection does too (:func:`carved_hull`): the wrist camera's look from above cuts the
overhead camera's slanted shadow back to its own, shorter one.

What the planner believes in is that hull, cut down to the box of the seen points (the
gravity-aligned box of :func:`reorient.perception.fit.gravity_aligned_box`, from the table to
its top: the wrist camera sees the object's outline from above to a millimetre or two), made an
object of a new kind (:func:`reorient.geometry.objects.register_seen_kind`, named by a digest of
its mesh) by :func:`seen_object`, whose model is built like any scan's (its resting poses and
pivot graph, rolls over its rounded parts included, its planning box). Standing an object with
no model up is putting it on the face that makes it tallest; its up axis is the box axis nearest
to the up direction of the hull's tallest resting pose (a bottle's base down, not its cap: both
as tall, the likelier face). Why the box's cut: the faces no camera saw are the shadow's, slanted
by the rays' slope (a lying soup can's tallest hull face from both cameras 9 and 28 deg off its
end in two of the first three tried; 12-33 deg in a third of the poses from the overhead camera
alone), so a goal on one asks for a turn about a line that is no edge on the table (the can's
hull stood up on it went 5 mm into the table), and a width taken across the shadow's flare put
grasps near the gripper's limit over it (every bleach cleanser of six was believed unreachable);
the box's faces are square to the table and its edges are the planner's pivot axes. Its mass is
that of a uniform solid of the primitives' density.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import trimesh
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection

from reorient.geometry.objects import PRIMITIVE_DENSITY, ObjectSpec, register_seen_kind
from reorient.geometry.stable import resting_heights, stable_poses
from reorient.perception.fit import EstimatedBox

#: Rays closer to horizontal than this [rad of elevation] are not continued to the table (a ray
#: grazing the table would put its shadow metres away).
MIN_RAY_DROP = np.radians(10.0)
#: Resting poses of a hull this close to its tallest height count as tallest too [m].
TALL_TIE = 0.005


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
    below = pts * [1.0, 1.0, 0.0] + [0.0, 0.0, table_z]  # each point's foot on the table
    verts = np.vstack([pts, floor, below])
    verts[:, 2] = np.maximum(verts[:, 2], table_z)  # noise below the table top
    hull = trimesh.convex.convex_hull(verts)
    if not hull.is_volume:
        raise ValueError("the seen points and their shadow span no volume")
    return hull


def carved_hull(
    views: Sequence[tuple[np.ndarray, np.ndarray]],
    table_z: float,
    box: EstimatedBox | None = None,
) -> trimesh.Trimesh:
    """The intersection of the visible hulls of several views of one object, each view its seen
    points (n, 3) and its camera's position (3,) [m], and of ``box`` (the seen points' box, from
    the table to its top) where given, as a watertight convex mesh in world.

    Raises:
        ValueError: For no views, a view :func:`visible_hull` refuses, or hulls that do not meet.
    """
    hulls = [visible_hull(points, eye, table_z) for points, eye in views]
    if not hulls:
        raise ValueError("a carved hull needs at least one view")
    if len(hulls) == 1 and box is None:
        return hulls[0]
    # Each hull as half-spaces n . x + d <= 0 (its facets' planes, outward normals).
    planes = np.vstack([_planes(h) for h in hulls] + ([] if box is None else [_box_planes(box)]))
    # A point strictly inside all of them: the centre of the largest ball inside (a linear
    # programme), which scipy's half-space intersection needs.
    norm = np.linalg.norm(planes[:, :3], axis=1)
    A = np.hstack([planes[:, :3], norm[:, None]])
    lp = linprog([0.0, 0.0, 0.0, -1.0], A_ub=A, b_ub=-planes[:, 3],
                 bounds=[(None, None)] * 3 + [(0.0, None)])  # fmt: skip
    if not lp.success or lp.x[3] <= 1e-4:
        raise ValueError("the views' hulls do not meet: no object both cameras agree on")
    corners = HalfspaceIntersection(planes, lp.x[:3]).intersections
    return trimesh.convex.convex_hull(corners)


def _box_planes(box: EstimatedBox) -> np.ndarray:
    """The six planes of a box standing on the table (n, d), n . x + d <= 0 inside, (6, 4)."""
    X = box.X_WB
    out = []
    for k in range(3):
        for sign in (1.0, -1.0):
            n = sign * X[:3, k]
            out.append([*n, -(n @ X[:3, 3]) - 0.5 * box.extents[k]])
    return np.array(out)


def _planes(hull: trimesh.Trimesh) -> np.ndarray:
    """A convex mesh's facet planes (n, d) with n . x + d <= 0 inside, (m, 4)."""
    n = np.asarray(hull.face_normals, dtype=float)
    d = -(n * np.asarray(hull.triangles_center)).sum(1)
    return np.hstack([n, d[:, None]])


def seen_object(box: EstimatedBox, hull: trimesh.Trimesh) -> tuple[ObjectSpec, np.ndarray]:
    """The object an object with no model is believed to be (see the module docstring): the
    carved ``hull`` (inside ``box``, the box of its seen points, :func:`carved_hull`) as an
    object of a kind registered for it, and its pose ``X_WO`` (4, 4): the body frame the box's,
    +z the box axis nearest to the up direction of the hull's tallest resting pose
    (:func:`tallest_up`), origin at the centre of the hull's box in that frame."""
    c, s = np.cos(box.yaw), np.sin(box.yaw)
    along, across = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
    vertical = np.array([0.0, 0.0, 1.0])
    axes = [(along, 0), (-along, 0), (across, 1), (-across, 1), (vertical, 2)]
    up = tallest_up(hull)
    z, k = max(axes, key=lambda a: float(a[0] @ up))
    x = along if k != 0 else across
    R = np.column_stack([x, np.cross(z, x), z])
    local = np.asarray(hull.vertices, dtype=float) @ R
    centre = 0.5 * (local.min(0) + local.max(0))
    X_WO = np.eye(4)
    X_WO[:3, :3], X_WO[:3, 3] = R, R @ centre
    mesh = trimesh.Trimesh(local - centre, np.asarray(hull.faces), process=False)
    kind = register_seen_kind(mesh, PRIMITIVE_DENSITY * float(mesh.volume))
    return ObjectSpec(kind, tuple(float(v) for v in mesh.extents)), X_WO


def tallest_up(hull: trimesh.Trimesh) -> np.ndarray:
    """The up direction of a convex object resting on its tallest resting pose (its height the
    extent along the face's normal; poses within ``TALL_TIE`` of the tallest go to the most
    probable: a bottle on its base rather than its cap), in the hull's frame, (3,)."""
    poses = stable_poses(hull)  # most probable first
    heights = resting_heights(hull, poses)
    tallest = poses[int(np.flatnonzero(heights >= heights.max() - TALL_TIE)[0])]
    return -tallest.normal_O / np.linalg.norm(tallest.normal_O)
