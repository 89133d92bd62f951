"""The object kinds (cuboid, cylinder, the YCB mustard bottle and more YCB scans) and what
"upright" means for each."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import numpy.typing as npt
import trimesh

from reorient import assets
from reorient.geometry.obb import OrientedBox

#: The study's three kinds: the default scene holds one of each.
OBJECT_KINDS = ("cuboid", "cylinder", "bottle")
#: The vendored YCB scans beyond the bottle (``data/ycb/``), in the order of their YCB ids.
YCB_KINDS = tuple(assets.ycb_assets())
#: The kinds that are a fixed scanned mesh (no dimensions to choose).
MESH_KINDS = ("bottle", *YCB_KINDS)
#: Every kind an :class:`ObjectSpec` can be.
ALL_KINDS = (*OBJECT_KINDS, *YCB_KINDS)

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
        kind: One of ``ALL_KINDS``.
        size: Cuboid: full side lengths (x, y, z) [m]. Cylinder: (radius, height) [m], axis along
            body z. The bottle and the other scans (``MESH_KINDS``): the extents of the vendored
            mesh (fixed, filled in by ``bottle()`` and ``scan()``).
    """

    kind: str
    size: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.kind not in ALL_KINDS:
            raise ValueError(f"Unknown object kind {self.kind!r}; valid kinds: {ALL_KINDS}")
        expected = 2 if self.kind == "cylinder" else 3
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
    def is_mesh(self) -> bool:
        """Whether it is a fixed scanned mesh (the bottle, a YCB object)."""
        return self.kind in MESH_KINDS

    @property
    def extents(self) -> np.ndarray:
        """Full side lengths of the object's box in its body frame, shape (3,) [m]."""
        if self.kind == "cylinder":
            r, h = self.size
            return np.array([2 * r, 2 * r, h])
        return np.array(self.size, dtype=float)

    @property
    def mass(self) -> float:
        """Mass [kg]: primitives from ``PRIMITIVE_DENSITY``, the bottle from its SDF (0.435 kg),
        the other scans from the YCB data."""
        if self.kind == "cuboid":
            return PRIMITIVE_DENSITY * float(np.prod(self.size))
        if self.kind == "cylinder":
            r, h = self.size
            return PRIMITIVE_DENSITY * np.pi * r**2 * h
        if self.kind == "bottle":
            return assets.BOTTLE_MASS
        return assets.ycb_assets()[self.kind].mass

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


@cache
def bottle_mesh() -> trimesh.Trimesh:
    """The bottle's watertight visual mesh in its body frame O (origin at its box centre), loaded
    once per process."""
    return trimesh.load_mesh(assets.BOTTLE_MESH, process=False)


@cache
def object_mesh(kind: str) -> trimesh.Trimesh:
    """The watertight visual mesh of a scanned kind (``MESH_KINDS``) in its body frame O (origin at
    its box centre), loaded once per process."""
    if kind == "bottle":
        return bottle_mesh()
    if kind not in YCB_KINDS:
        raise ValueError(f"{kind!r} is not a scanned object; valid: {MESH_KINDS}")
    return trimesh.load_mesh(assets.ycb_assets()[kind].mesh, process=False)


def upright_axes(
    kind: str, extents: npt.ArrayLike, R_WO: npt.ArrayLike | None = None
) -> np.ndarray:
    """Unit axes any of which pointing to world +z counts as upright, shape (k, 3).

    The one rule for every object kind, for the success test and for planning alike:

    - cuboid: its longest axis, either direction; a side within ``CUBE_RATIO`` of the longest
      counts too (a cube: any axis, either way);
    - cylinder: its axis (body z), either direction;
    - bottle: body +z only (cap up);
    - the other scans: their YCB frame's +z only (cap or opening up; ``upright_axis`` of their
      ``provenance.json``).

    Args:
        kind: One of ``ALL_KINDS``.
        extents: Full side lengths of the object's box along its body axes, shape (3,) [m].
        R_WO: Object orientation in world, shape (3, 3); None gives the body-frame axes.
    """
    if kind not in ALL_KINDS:
        raise ValueError(f"Unknown object kind {kind!r}; valid kinds: {ALL_KINDS}")
    eye = np.eye(3)
    if kind == "bottle":
        axes = eye[[2]]
    elif kind in YCB_KINDS:
        axes = np.array([assets.ycb_assets()[kind].upright_axis], dtype=float)
    elif kind == "cylinder":
        axes = np.stack([eye[2], -eye[2]])
    else:
        ext = np.asarray(extents, dtype=float)
        longest = ext.max()
        idx = [i for i in range(3) if ext[i] * CUBE_RATIO >= longest]
        axes = np.concatenate([eye[idx], -eye[idx]])
    if R_WO is None:
        return axes
    return axes @ np.asarray(R_WO, dtype=float)[:3, :3].T


def lowest_point_offset(obj: ObjectSpec, R_WO: npt.ArrayLike) -> float:
    """Height of the object's lowest point below its origin for orientation ``R_WO`` [m] (<= 0).

    The one rule for every kind: cuboid, its lowest of 8 vertices; cylinder, analytically (half
    height along the axis plus the rim radius); the scans, the vertices of :func:`object_mesh`
    (visual mesh, body frame).
    """
    R = np.asarray(R_WO, dtype=float)[:3, :3]
    if obj.kind == "cuboid":
        return -float(np.abs(R[2]) @ (0.5 * obj.extents))
    if obj.kind == "cylinder":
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

    Cuboids and cylinders use their exact box. The bottle lies on its curved side, so no face of
    its minimum-volume box is flat on the table and none of its edges touches it; its box is taken
    aligned with the table instead: one axis vertical, one along the horizontal projection of its
    cap axis, extents from the mesh points, so the bottom face lies on the table and its bottom
    edge at the base end says which side it pivots over. That edge is the corner of the box, about
    8 mm outside the bottle's rounded base rim; the box keeps the mesh points, and
    :func:`reorient.geometry.edges.pivot_screw` rolls them over the rim for the real motion.
    The other scans take the same table-aligned box about their up axis (for a box-shaped one
    lying on a face it is its plain box; for a can, the bottle's case), and standing or upside
    down a box with one axis vertical too, so that its edges on the table are level (the
    roll over them needs a horizontal axis); the bottle too upside down, standing upright it
    keeps its plain box (it is not pivoted from there).
    """
    X = np.asarray(X_WO, dtype=float)
    if obj.kind == "cuboid":
        return OrientedBox.from_box(obj.extents, X)
    if obj.kind == "cylinder":
        return OrientedBox.from_cylinder(obj.size[0], obj.size[1], X)
    mesh = object_mesh(obj.kind)
    pts = np.asarray(mesh.vertices) @ X[:3, :3].T + X[:3, 3]
    a = X[:3, 2].copy()
    a[2] = 0.0
    z = np.array([0.0, 0.0, 1.0])
    if np.linalg.norm(a) < 0.3 and obj.kind == "bottle" and X[2, 2] > 0.0:  # standing upright
        return OrientedBox.from_mesh(mesh, X)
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
