"""The object kinds and what every object of a kind shares: the registry (:data:`KINDS`).

An object kind is one entry of :data:`KINDS`, an :class:`ObjectKind`: its shape (``box`` or
``cylinder`` built from its dimensions, or a fixed scanned ``mesh``), its mass, the body axis that
points up when it stands, its collision parts, its colour and its perception estimator. The
study's cuboid and cylinder are primitives; the YCB mustard bottle and the other vendored YCB
scans are ordinary scans, each with its mesh and its YCB frame. Everything else about an object
(its planning box, the points tested against the table, its upright axes and symmetry, its
resting poses and pivot graph, the grasp-raise limit) is computed from its shape by one rule for
all (here and in :mod:`reorient.geometry.mesh_object`), so no code outside these two modules
asks what an object's kind is called (``tests/test_architecture.py`` checks it).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import numpy.typing as npt
import trimesh

from reorient import assets
from reorient.geometry.obb import OrientedBox

#: How an object's shape is given: a box or a cylinder from its dimensions, or a scanned mesh.
SHAPES = ("box", "cylinder", "mesh")
#: The perception estimators (:mod:`reorient.perception.perceive`): a box fitted to a cuboid's
#: top face, a cylinder's lying circle, a scan's mesh registered to the points.
ESTIMATORS = ("top_face_box", "lying_circle", "mesh_registration")


@dataclass(frozen=True)
class ObjectKind:
    """What every object of one kind shares.

    Attributes:
        name: The kind's name (``cuboid``, ``bottle``, ``sugar_box``, ...).
        shape: One of :data:`SHAPES`.
        dimensions: The names of its size values (``ObjectSpec.size``), e.g. ``("radius",
            "height")``; a scan has none (its size is its mesh's).
        rgba: Its colour in the simulator and the figures.
        mesh: A scan's watertight visual mesh (body frame: origin at its box centre, +z its
            YCB frame's).
        collision_parts: A scan's convex collision meshes (made once by the prepare scripts).
        mass: A scan's mass [kg]; a primitive's is ``PRIMITIVE_DENSITY`` times its volume.
        upright_axis: A scan's body axis that points up when it stands (that way only); a
            primitive's upright axes come from its dimensions (:func:`upright_axes`).
        estimator: The depth-perception estimator for it (one of :data:`ESTIMATORS`), None where
            depth perception has none yet.
        seen: Whether it is a hull made from what the cameras saw of an object with no model
            (:func:`register_seen_kind`): a kind the planner believes in, never one the simulator
            holds.
    """

    name: str
    shape: str
    dimensions: tuple[str, ...] = ()
    rgba: tuple[float, float, float, float] = (0.55, 0.75, 0.35, 1.0)
    mesh: Path | None = None
    collision_parts: tuple[Path, ...] = ()
    mass: float | None = None
    upright_axis: tuple[float, float, float] | None = None
    estimator: str | None = None
    seen: bool = False

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"Unknown shape {self.shape!r} of kind {self.name!r}; valid: {SHAPES}")
        if self.estimator is not None and self.estimator not in ESTIMATORS:
            raise ValueError(f"Unknown estimator {self.estimator!r}; valid: {ESTIMATORS}")

    @property
    def is_mesh(self) -> bool:
        """Whether it is a fixed scanned mesh (no dimensions to choose)."""
        return self.shape == "mesh"


def _registry() -> dict[str, ObjectKind]:
    """The vendored kinds: the two primitives, the mustard bottle and the YCB scans (in the
    order of their YCB ids)."""
    kinds = [
        ObjectKind("cuboid", "box", ("x", "y", "z"), (0.85, 0.35, 0.25, 1.0),
                   estimator="top_face_box"),
        ObjectKind("cylinder", "cylinder", ("radius", "height"), (0.25, 0.55, 0.85, 1.0),
                   estimator="lying_circle"),
        ObjectKind("bottle", "mesh", (), (0.95, 0.80, 0.10, 1.0), assets.BOTTLE_MESH,
                   tuple(sorted(assets.BOTTLE_DIR.glob("collision_*.obj"))), assets.BOTTLE_MASS,
                   (0.0, 0.0, 1.0), estimator="mesh_registration"),
    ]  # fmt: skip
    kinds += [
        ObjectKind(k, "mesh", (), mesh=a.mesh, collision_parts=a.collision_parts, mass=a.mass,
                   upright_axis=a.upright_axis, estimator="mesh_registration")
        for k, a in assets.ycb_assets().items()
    ]  # fmt: skip
    return {k.name: k for k in kinds}


#: Every object kind, by name.
KINDS: dict[str, ObjectKind] = _registry()
#: The study's three kinds: the default scene holds one of each.
OBJECT_KINDS = ("cuboid", "cylinder", "bottle")
#: The vendored YCB scans beyond the bottle (``data/ycb/``), in the order of their YCB ids.
YCB_KINDS = tuple(assets.ycb_assets())
#: The kinds that are a fixed scanned mesh (no dimensions to choose).
MESH_KINDS = tuple(k for k, v in KINDS.items() if v.is_mesh)
#: Every kind an :class:`ObjectSpec` can be.
ALL_KINDS = tuple(KINDS)
#: The kinds depth perception can estimate (those with an estimator).
PERCEIVED_KINDS = tuple(k for k, v in KINDS.items() if v.estimator is not None)


#: The kinds made from what the cameras saw (:func:`register_seen_kind`), and their meshes, by
#: name: apart from the vendored registry :data:`KINDS`, which they never join.
_SEEN_KINDS: dict[str, ObjectKind] = {}
_SEEN_MESHES: dict[str, trimesh.Trimesh] = {}
#: The name of a seen hull's kind starts with this; the rest is a digest of its mesh.
SEEN_PREFIX = "seen-"
#: A seen hull's colour in the figures (grey: no kind known).
SEEN_RGBA = (0.6, 0.6, 0.6, 1.0)


def register_seen_kind(mesh: trimesh.Trimesh, mass: float) -> str:
    """Register the shape an object with no model is believed to have, from what the cameras
    saw (:mod:`reorient.perception.hull`), as an object kind and return its name: its mesh
    (watertight, convex, in its body frame: origin at its box centre, +z the axis that points up
    when it stands) and its mass [kg]. The name is a digest of the mesh, so that the
    same hull is the same kind in every process and a look that sees the same hull again makes
    no new kind; a kind lives as long as its process (a scene's looks make a few dozen)."""
    verts = np.ascontiguousarray(np.round(np.asarray(mesh.vertices, dtype=float), 7))
    faces = np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.int64))
    name = SEEN_PREFIX + hashlib.sha1(verts.tobytes() + faces.tobytes()).hexdigest()[:16]
    if name not in _SEEN_KINDS:
        _SEEN_MESHES[name] = mesh
        _SEEN_KINDS[name] = ObjectKind(
            name, "mesh", (), SEEN_RGBA, mass=float(mass), upright_axis=(0.0, 0.0, 1.0), seen=True
        )
    return name


def object_kind(kind: str) -> ObjectKind:
    """The registry's entry for ``kind``.

    Raises:
        ValueError: For a kind that is not registered (the valid ones are listed).
    """
    if kind in _SEEN_KINDS:
        return _SEEN_KINDS[kind]
    if kind not in KINDS:
        raise ValueError(f"Unknown object kind {kind!r}; valid kinds: {ALL_KINDS}")
    return KINDS[kind]


#: Density of the primitive objects [kg/m^3] (light wood: a 5 x 5 x 15 cm box is 0.19 kg).
PRIMITIVE_DENSITY = 500.0

#: Sides within this ratio of the longest make a cuboid a "cube": any of those axes is up.
CUBE_RATIO = 1.05
#: Largest tilt of an upright axis from world +z that counts as upright [deg]: the success test
#: (:mod:`reorient.rollout.judge`) and the planner's limit on a pivot's residual tilt.
UPRIGHT_TOL_DEG = 5.0


@dataclass(frozen=True)
class ObjectSpec:
    """An object to reorient, described in its body frame O.

    Attributes:
        kind: One of ``ALL_KINDS`` (the registry :data:`KINDS`).
        size: Its kind's ``dimensions``: a box's full side lengths (x, y, z) [m], a cylinder's
            (radius, height) [m] with its axis along body z; a scan's (``MESH_KINDS``) the
            extents of its mesh (fixed, filled in by ``bottle()`` and ``scan()``).
    """

    kind: str
    size: tuple[float, ...]

    def __post_init__(self) -> None:
        info = object_kind(self.kind)
        expected = len(info.dimensions) or 3
        if len(self.size) != expected or any(float(v) <= 0.0 for v in self.size):
            raise ValueError(
                f"{self.kind} needs {expected} positive size values, got {tuple(self.size)}"
            )

    @classmethod
    def cuboid(cls, x: float, y: float, z: float) -> ObjectSpec:
        """A box with full side lengths x, y, z [m] along its body axes."""
        return cls("cuboid", (float(x), float(y), float(z)))

    @classmethod
    def cylinder(cls, radius: float, height: float) -> ObjectSpec:
        """A solid cylinder [m], axis along body z."""
        return cls("cylinder", (float(radius), float(height)))

    @classmethod
    def bottle(cls) -> ObjectSpec:
        """The YCB 006_mustard_bottle scan, cap toward body +z."""
        return cls("bottle", tuple(float(v) for v in bottle_mesh().extents))

    @classmethod
    def scan(cls, kind: str) -> ObjectSpec:
        """A vendored scan by kind (``MESH_KINDS``: the bottle or a YCB object), +z its upright.

        Raises:
            ValueError: For a kind that is not a scan (the valid ones are listed).
        """
        if kind not in MESH_KINDS:
            raise ValueError(f"{kind!r} is not a scanned object; valid: {MESH_KINDS}")
        return cls(kind, tuple(float(v) for v in object_mesh(kind).extents))

    @property
    def info(self) -> ObjectKind:
        """Its kind's registry entry."""
        return object_kind(self.kind)

    @property
    def shape(self) -> str:
        """Its kind's shape (:data:`SHAPES`)."""
        return object_kind(self.kind).shape

    @property
    def is_mesh(self) -> bool:
        """Whether it is a fixed mesh (the bottle, a YCB object, a seen hull)."""
        return object_kind(self.kind).is_mesh

    @property
    def is_seen_hull(self) -> bool:
        """Whether it is the hull of an object with no model, made from what the cameras saw
        (:func:`register_seen_kind`)."""
        return object_kind(self.kind).seen

    @property
    def extents(self) -> np.ndarray:
        """Full side lengths of the object's box in its body frame, shape (3,) [m]."""
        if self.shape == "cylinder":
            r, h = self.size
            return np.array([2 * r, 2 * r, h])
        return np.array(self.size, dtype=float)

    @property
    def mass(self) -> float:
        """Mass [kg]: a primitive's from ``PRIMITIVE_DENSITY``, a scan's from its kind (the
        bottle's from its SDF, 0.435 kg; the others' from the YCB data)."""
        fixed = object_kind(self.kind).mass
        if fixed is not None:
            return fixed
        if self.shape == "cylinder":
            r, h = self.size
            return PRIMITIVE_DENSITY * np.pi * r**2 * h
        return PRIMITIVE_DENSITY * float(np.prod(self.size))

    def upright_axes_O(self) -> np.ndarray:
        """Body-frame unit axes any of which pointing to world +z counts as upright, shape (k, 3).

        See :func:`upright_axes` (the one rule, also used for bare boxes).
        """
        return upright_axes(self.kind, self.extents)

    def upright_axes_W(self, X_WO: npt.ArrayLike) -> np.ndarray:
        """``upright_axes_O`` expressed in world for an object at pose ``X_WO``, shape (k, 3)."""
        R_WO = np.asarray(X_WO, dtype=float)[:3, :3]
        return self.upright_axes_O() @ R_WO.T

    def label(self) -> str:
        """Short human-readable description, e.g. ``cuboid 0.05x0.06x0.16``."""
        if self.is_mesh:
            return self.kind
        return f"{self.kind} " + "x".join(f"{v:.3f}" for v in self.size)


def bottle_mesh() -> trimesh.Trimesh:
    """The mustard bottle's watertight visual mesh in its body frame O (origin at its box
    centre): ``object_mesh("bottle")``."""
    return object_mesh("bottle")


@cache
def object_mesh(kind: str) -> trimesh.Trimesh:
    """The watertight visual mesh of a scanned kind (``MESH_KINDS``) in its body frame O (origin at
    its box centre), loaded once per process; a seen shape's as registered
    (:func:`register_seen_kind`)."""
    if kind in _SEEN_MESHES:
        return _SEEN_MESHES[kind]
    mesh = object_kind(kind).mesh
    if mesh is None:
        raise ValueError(f"{kind!r} is not a scanned object; valid: {MESH_KINDS}")
    return trimesh.load_mesh(mesh, process=False)


def upright_axes(
    kind: str, extents: npt.ArrayLike, R_WO: npt.ArrayLike | None = None
) -> np.ndarray:
    """Unit axes any of which pointing to world +z counts as upright, shape (k, 3).

    The one rule for every object kind, for the success test and for planning alike, by its
    shape:

    - a box: its longest axis, either direction; a side within ``CUBE_RATIO`` of the longest
      counts too (a cube: any axis, either way);
    - a cylinder: its axis (body z), either direction;
    - a scan: its kind's ``upright_axis`` only (the YCB frame's +z: cap or opening up; for the
      scans beyond the bottle from their ``provenance.json``).

    Args:
        kind: One of ``ALL_KINDS``.
        extents: Full side lengths of the object's box along its body axes, shape (3,) [m].
        R_WO: Object orientation in world, shape (3, 3); None gives the body-frame axes.
    """
    info = object_kind(kind)
    eye = np.eye(3)
    if info.upright_axis is not None:
        axes = np.array([info.upright_axis], dtype=float)
    elif info.shape == "cylinder":
        axes = np.stack([eye[2], -eye[2]])
    else:
        ext = np.asarray(extents, dtype=float)
        longest = ext.max()
        idx = [i for i in range(3) if ext[i] * CUBE_RATIO >= longest]
        axes = np.concatenate([eye[idx], -eye[idx]])
    if R_WO is None:
        return axes
    return axes @ np.asarray(R_WO, dtype=float)[:3, :3].T


def upright_either_way(axes: npt.ArrayLike) -> bool:
    """Whether upright axes (:func:`upright_axes`, shape (k, 3)) count their first axis upside down
    too: a box's and a cylinder's, not a scan's."""
    axes = np.atleast_2d(np.asarray(axes, dtype=float))
    return bool(any(np.allclose(a, -axes[0]) for a in axes))


def lowest_point_offset(obj: ObjectSpec, R_WO: npt.ArrayLike) -> float:
    """Height of the object's lowest point below its origin for orientation ``R_WO`` [m] (<= 0).

    The one rule for every kind, by its shape: a box, its lowest of 8 vertices; a cylinder,
    analytically (half height along the axis plus the rim radius); a scan, the vertices of
    :func:`object_mesh` (visual mesh, body frame).
    """
    R = np.asarray(R_WO, dtype=float)[:3, :3]
    if obj.shape == "box":
        return -float(np.abs(R[2]) @ (0.5 * obj.extents))
    if obj.shape == "cylinder":
        r, h = obj.size
        az = R[2, 2]
        return -float(0.5 * h * abs(az) + r * np.sqrt(max(0.0, 1.0 - az**2)))
    return float((np.asarray(object_mesh(obj.kind).vertices) @ R.T)[:, 2].min())


def lowest_point_height(obj: ObjectSpec, X_WO: npt.ArrayLike, table_z: float) -> float:
    """Height of the object's lowest point above the table top at ``table_z`` [m] (negative:
    below it)."""
    X = np.asarray(X_WO, dtype=float)
    return float(X[2, 3] + lowest_point_offset(obj, X[:3, :3]) - table_z)


def resting_pose_on_table(
    obj: ObjectSpec, R_WO: npt.ArrayLike, xy: npt.ArrayLike, table_z: float
) -> np.ndarray:
    """Pose ``X_WO`` with orientation ``R_WO`` whose lowest point touches the table top at
    ``table_z`` [m], origin above ``xy`` [m]."""
    R = np.asarray(R_WO, dtype=float)
    X = np.eye(4)
    X[:3, :3] = R
    X[:2, 3] = np.asarray(xy, dtype=float)[:2]
    X[2, 3] = table_z - lowest_point_offset(obj, R)
    return X


def object_box(obj: ObjectSpec, X_WO: npt.ArrayLike) -> OrientedBox:
    """The oriented box used for planning, its axis i matched to body axis i.

    Boxes and cylinders use their exact box. A scan lying on a curved side (the mustard bottle, a
    can) has no face of its minimum-volume box flat on the table and none of its edges touching
    it, so every scan's box is taken aligned with the table instead: one axis vertical, one along
    the horizontal projection of its body z (the cap axis), extents from the mesh points, so the
    bottom face lies on the table and its bottom edge at the base end says which side it pivots
    over. For the bottle that edge is the corner of the box, about 8 mm outside its rounded base
    rim; the box keeps the mesh points, and :func:`reorient.geometry.edges.pivot_screw` rolls them
    over the rim for the real motion. For a box-shaped scan lying on a face it is its plain box.
    Standing or upside down, a scan's box has one axis vertical too, so that its edges on the
    table are level (the roll over them needs a horizontal axis).
    """
    X = np.asarray(X_WO, dtype=float)
    if obj.shape == "box":
        return OrientedBox.from_box(obj.extents, X)
    if obj.shape == "cylinder":
        return OrientedBox.from_cylinder(obj.size[0], obj.size[1], X)
    mesh = object_mesh(obj.kind)
    pts = np.asarray(mesh.vertices) @ X[:3, :3].T + X[:3, 3]
    a = X[:3, 2].copy()
    a[2] = 0.0
    z = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(a) < 0.3:  # standing or upside down: vertical, and body x made level
        x = X[:3, 0] - (X[:3, 0] @ z) * z
        x /= np.linalg.norm(x)
        up = np.sign(X[2, 2]) * z
        return _table_aligned_box(pts, X, np.column_stack([x, np.cross(up, x), up]))
    a /= np.linalg.norm(a)
    b = np.cross(z, a)
    # Box axes ordered as the body axes: 2 = cap axis; 0 and 1 = the other two, right-handed.
    if abs(X[:3, 1] @ z) > abs(X[:3, 0] @ z):
        return _table_aligned_box(pts, X, np.column_stack([b, z, a]))
    return _table_aligned_box(pts, X, np.column_stack([z, -b, a]))


def _table_aligned_box(pts: np.ndarray, X: np.ndarray, R: np.ndarray) -> OrientedBox:
    """The box with axes ``R`` (columns) around the points ``pts`` of an object at ``X``."""
    local = (pts - X[:3, 3]) @ R
    lo, hi = local.min(axis=0), local.max(axis=0)
    X_WB = np.eye(4)
    X_WB[:3, :3] = R
    X_WB[:3, 3] = X[:3, 3] + R @ (0.5 * (lo + hi))
    return OrientedBox(X_WB, hi - lo, pts)
