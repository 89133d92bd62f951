"""The object kinds (cuboid, cylinder, YCB mustard bottle) and what "upright" means for each."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from reorient import assets

if TYPE_CHECKING:
    import trimesh

OBJECT_KINDS = ("cuboid", "cylinder", "bottle")

#: Density of the primitive objects [kg/m^3] (light wood: a 5 x 5 x 15 cm box is 0.19 kg).
PRIMITIVE_DENSITY = 500.0

#: Sides within this ratio of the longest make a cuboid a "cube": any of those axes is up.
CUBE_RATIO = 1.05


@dataclass(frozen=True)
class ObjectSpec:
    """An object to reorient, described in its body frame O.

    Attributes:
        kind: One of ``OBJECT_KINDS``.
        size: Cuboid: full side lengths (x, y, z) [m]. Cylinder: (radius, height) [m], axis along
            body z. Bottle: the extents of the vendored scan (fixed, filled in by ``bottle()``).
    """

    kind: str
    size: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.kind not in OBJECT_KINDS:
            raise ValueError(f"Unknown object kind {self.kind!r}; valid kinds: {OBJECT_KINDS}")
        expected = {"cuboid": 3, "cylinder": 2, "bottle": 3}[self.kind]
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

    @property
    def extents(self) -> np.ndarray:
        """Full side lengths of the object's box in its body frame, shape (3,) [m]."""
        if self.kind == "cylinder":
            r, h = self.size
            return np.array([2 * r, 2 * r, h])
        return np.array(self.size, dtype=float)

    @property
    def mass(self) -> float:
        """Mass [kg]: primitives from ``PRIMITIVE_DENSITY``, the bottle from its SDF (0.435 kg)."""
        if self.kind == "cuboid":
            return PRIMITIVE_DENSITY * float(np.prod(self.size))
        if self.kind == "cylinder":
            r, h = self.size
            return PRIMITIVE_DENSITY * np.pi * r**2 * h
        return assets.BOTTLE_MASS

    def upright_axes_O(self) -> np.ndarray:
        """Body-frame unit axes any of which pointing to world +z counts as upright, shape (k, 3).

        Cuboid: its longest axis, either direction (a cube: any axis). Cylinder: its axis, either
        direction. Bottle: +z only (cap up).
        """
        eye = np.eye(3)
        if self.kind == "bottle":
            return eye[[2]]
        if self.kind == "cylinder":
            return np.stack([eye[2], -eye[2]])
        ext = self.extents
        longest = ext.max()
        axes = [i for i in range(3) if ext[i] * CUBE_RATIO >= longest]
        return np.concatenate([eye[axes], -eye[axes]])

    def upright_axes_W(self, X_WO: npt.ArrayLike) -> np.ndarray:
        """``upright_axes_O`` expressed in world for an object at pose ``X_WO``, shape (k, 3)."""
        R_WO = np.asarray(X_WO, dtype=float)[:3, :3]
        return self.upright_axes_O() @ R_WO.T

    def label(self) -> str:
        """Short human-readable description, e.g. ``cuboid 0.05x0.06x0.16``."""
        if self.kind == "bottle":
            return "bottle"
        return f"{self.kind} " + "x".join(f"{v:.3f}" for v in self.size)


@cache
def bottle_mesh() -> trimesh.Trimesh:
    """The bottle's visual mesh in its body frame, loaded once."""
    return assets.load_bottle_mesh()
