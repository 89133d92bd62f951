"""Oriented bounding boxes (OBB) of the objects to reorient: vertices, edges and faces in world.

The box frame ``Bx`` (``X_WB`` below) sits at the box centre; its axis ``i`` is matched to the
object's body axis ``i`` (see ``docs/conventions.md``), so ``extents[2]`` of the bottle is always
its cap axis, whatever order the OBB fitter returned its sides in.

Numbering (fixed, used by :mod:`reorient.geometry.edges` and the notebooks):

- vertex ``k`` (0..7) has the sign bits of ``k`` along box axes 0, 1, 2: bit ``i`` of ``k`` set
  means ``+extents[i] / 2`` along axis ``i``, clear means ``-extents[i] / 2``;
- edge ``4 * i + j`` runs along box axis ``i`` and joins the two vertices that differ only in
  bit ``i``; ``j`` counts the four such pairs in increasing order of their lower vertex:
  edges 0-3 are (0,1) (2,3) (4,5) (6,7), edges 4-7 are (0,2) (1,3) (4,6) (5,7), edges 8-11 are
  (0,4) (1,5) (2,6) (3,7);
- face ``2 * i`` has outward normal ``+axis i``, face ``2 * i + 1`` has ``-axis i``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

#: Vertex sign pattern, shape (8, 3): row k holds the signs (+-1) of vertex k along axes 0, 1, 2.
VERTEX_SIGNS = np.array([[1 if (k >> i) & 1 else -1 for i in range(3)] for k in range(8)], float)
#: Vertex index pairs of the 12 edges, shape (12, 2), in the order described in the module doc.
EDGE_INDICES = np.array(
    [(k, k | (1 << i)) for i in range(3) for k in range(8) if not (k >> i) & 1], dtype=int
)
#: Box axis each edge runs along, shape (12,).
EDGE_AXIS = np.repeat(np.arange(3), 4)


def _readonly(a: npt.ArrayLike) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def validate_transform(X: npt.ArrayLike, name: str = "X_WO", atol: float = 1e-6) -> np.ndarray:
    """Check that ``X`` is a 4x4 rigid transform and return it as a float array.

    Args:
        X: Candidate homogeneous transform, shape (4, 4).
        name: Name used in the error message.
        atol: Tolerance on orthonormality, determinant and the last row.

    Raises:
        ValueError: If the shape is wrong, entries are not finite, the last row is not
            ``[0, 0, 0, 1]`` or the rotation block is not a proper rotation.
    """
    X = np.asarray(X, dtype=float)
    if X.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 homogeneous transform, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{name} has non-finite entries")
    if not np.allclose(X[3], [0.0, 0.0, 0.0, 1.0], atol=atol):
        raise ValueError(f"{name} is not a rigid transform: last row is {X[3]}, not [0, 0, 0, 1]")
    R = X[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=atol) or abs(np.linalg.det(R) - 1.0) > atol:
        raise ValueError(
            f"{name} is not a rigid transform: its rotation block is not orthonormal with det +1 "
            f"(det = {np.linalg.det(R):.6f})"
        )
    return X


def match_axes(R_OA: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Permute and sign-flip the columns of a rotation so that column i best matches body axis i.

    The permutation maximises ``sum_i |R_OA[i, perm[i]]|`` (ties go to the first permutation in
    lexicographic order); each column is then flipped to point along ``+`` body axis ``i``. If that
    leaves a left-handed frame, the least aligned column is flipped back.

    Args:
        R_OA: Rotation whose columns are box axes in the body frame O, shape (3, 3).

    Returns:
        ``(R_OB, perm)``: the reordered rotation, shape (3, 3), with ``R_OB[:, i] = +-R_OA[:,
        perm[i]]``, and the permutation, shape (3,), to apply to the extents.
    """
    R_OA = np.asarray(R_OA, dtype=float)
    A = np.abs(R_OA)
    perm = max(itertools.permutations(range(3)), key=lambda p: sum(A[i, p[i]] for i in range(3)))
    perm_arr = np.array(perm)
    R_OB = R_OA[:, perm_arr].copy()
    signs = np.where(np.diag(R_OB) < 0.0, -1.0, 1.0)
    R_OB *= signs
    if np.linalg.det(R_OB) < 0.0:
        R_OB[:, int(np.argmin(np.abs(np.diag(R_OB))))] *= -1.0
    return R_OB, perm_arr


@dataclass(frozen=True, eq=False)
class OrientedBox:
    """An oriented bounding box in world.

    Attributes:
        X_WB: Pose of the box frame (centre and axes) in world, shape (4, 4).
        extents: Full side lengths along box axes 0, 1, 2, shape (3,) [m].
        points_W: Object points (mesh vertices) in world for width queries, shape (k, 3) [m];
            ``None`` for primitives, whose cross-section is the box's.
    """

    X_WB: np.ndarray
    extents: np.ndarray
    points_W: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        X_WB = validate_transform(self.X_WB, "X_WB")
        extents = np.asarray(self.extents, dtype=float)
        if extents.shape != (3,) or not np.all(np.isfinite(extents)) or np.any(extents <= 0.0):
            raise ValueError(f"extents must be 3 positive side lengths [m], got {self.extents}")
        object.__setattr__(self, "X_WB", _readonly(X_WB))
        object.__setattr__(self, "extents", _readonly(extents))
        if self.points_W is not None:
            pts = np.asarray(self.points_W, dtype=float)
            if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
                raise ValueError(f"points_W must have shape (k, 3), got {pts.shape}")
            object.__setattr__(self, "points_W", _readonly(pts))

    @classmethod
    def from_box(cls, size: npt.ArrayLike, X_WO: npt.ArrayLike) -> OrientedBox:
        """Box of a cuboid: its own frame, side lengths ``size`` along body x, y, z [m]."""
        return cls(validate_transform(X_WO), np.asarray(size, dtype=float))

    @classmethod
    def from_cylinder(cls, radius: float, height: float, X_WO: npt.ArrayLike) -> OrientedBox:
        """Box of a cylinder with its axis along body z.

        The cylinder is symmetric about its axis, so any roll of the box about it bounds it
        equally well; the box is rolled so that axis 0 is horizontal (signed toward body +x) and
        a cylinder lying on its side has a box face, and so four box edges, on the table.

        Args:
            radius: Cylinder radius [m].
            height: Cylinder length along body z [m].
            X_WO: Pose of the cylinder's body frame (centred) in world, shape (4, 4).
        """
        X_WO = validate_transform(X_WO)
        if not (radius > 0.0 and height > 0.0):
            raise ValueError(f"radius and height must be positive, got {radius}, {height}")
        R_WO = X_WO[:3, :3]
        z = R_WO[:, 2]
        x = np.cross(z, [0.0, 0.0, 1.0])
        if np.linalg.norm(x) < 1e-9:  # axis vertical: keep the body's roll
            x = R_WO[:, 0]
        x = x / np.linalg.norm(x)
        if x @ R_WO[:, 0] < 0.0:
            x = -x
        X_WB = X_WO.copy()
        X_WB[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        return cls(X_WB, np.array([2.0 * radius, 2.0 * radius, height]))

    @classmethod
    def from_mesh(cls, mesh: Any, X_WO: npt.ArrayLike) -> OrientedBox:
        """Minimum-volume box of a trimesh mesh given in the body frame O.

        ``trimesh`` returns the box sides in ascending order of length, with a frame to match, so
        its axis 0 is in general not the body's x axis. The axes are reordered and flipped with
        :func:`match_axes` so that box axis ``i`` is the one most aligned with body axis ``i``.

        Args:
            mesh: ``trimesh.Trimesh`` in the body frame O.
            X_WO: Pose of the body frame in world, shape (4, 4).
        """
        X_WO = validate_transform(X_WO)
        obb = mesh.bounding_box_oriented.primitive  # cached by trimesh per mesh
        X_OA = np.asarray(obb.transform, dtype=float)
        R_OB, perm = match_axes(X_OA[:3, :3])
        X_OB = np.eye(4)
        X_OB[:3, :3] = R_OB
        X_OB[:3, 3] = X_OA[:3, 3]
        verts_O = np.asarray(mesh.vertices, dtype=float)
        points_W = verts_O @ X_WO[:3, :3].T + X_WO[:3, 3]
        return cls(X_WO @ X_OB, np.asarray(obb.extents, dtype=float)[perm], points_W)

    @property
    def center(self) -> np.ndarray:
        """Box centre in world, shape (3,) [m]."""
        return self.X_WB[:3, 3]

    @property
    def R_WB(self) -> np.ndarray:
        """Box axes in world as columns, shape (3, 3)."""
        return self.X_WB[:3, :3]

    @property
    def vertices(self) -> np.ndarray:
        """Corner points in world, shape (8, 3) [m]; vertex k has the sign bits of k."""
        return self.center + (VERTEX_SIGNS * (self.extents / 2.0)) @ self.R_WB.T

    @property
    def edge_indices(self) -> np.ndarray:
        """Vertex index pairs of the edges, shape (12, 2)."""
        return EDGE_INDICES

    @property
    def edge_axis(self) -> np.ndarray:
        """Box axis (0, 1, 2) each edge runs along, shape (12,)."""
        return EDGE_AXIS

    @property
    def edges(self) -> np.ndarray:
        """Edge end points in world, shape (12, 2, 3) [m]."""
        return self.vertices[EDGE_INDICES]

    @property
    def face_normals(self) -> np.ndarray:
        """Outward face normals in world, shape (6, 3): face 2i is +axis i, face 2i+1 is -axis i."""
        return np.repeat(self.R_WB.T, 2, axis=0) * np.tile([1.0, -1.0], 3)[:, None]
