"""Seeded random fallen scenes: object sizes, resting faces, yaw and position on the table.

Scene ``i`` of a run with seed ``S`` is drawn from ``np.random.default_rng([S, i])`` alone, so it
is the same whatever the number of trials or workers.

Ranges (all sizes graspable across the 80 mm opening with a 10 mm margin):

- cuboid: two short sides uniform in [40, 65] mm, the long side in [100, 180] mm; it lies on one
  of the four faces parallel to its long axis (never on an end: that is upright);
- cylinder: radius [20, 32] mm, height [100, 180] mm, lying on its side;
- bottle: the YCB scan (0.097 x 0.067 x 0.191 m), lying on one of its four sides;
- yaw uniform in [0, 2 pi);
- position: the object's centre uniform in the reachable region ``REGION_X`` x ``REGION_Y``,
  at least ``CLEARANCE`` between the footprints of any two objects (rejection sampling).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import OBJECT_KINDS, ObjectSpec, resting_pose_on_table
from reorient.sim.scene import TABLE_Z

#: Reachable region for object centres in world x and y [m].
REGION_X = (0.40, 0.62)
REGION_Y = (-0.35, 0.35)
#: Minimum gap between object footprints [m] (room for the fingers and the pivot).
CLEARANCE = 0.06
CUBOID_SHORT = (0.040, 0.065)
CUBOID_LONG = (0.100, 0.180)
CYLINDER_RADIUS = (0.020, 0.032)
CYLINDER_HEIGHT = (0.100, 0.180)


@dataclass(frozen=True, eq=False)
class PlacedObject:
    """An object and its initial pose ``X_WO`` (before settling), shape (4, 4)."""

    spec: ObjectSpec
    X_WO: np.ndarray


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """The generator for scene ``index`` of a run with ``seed``."""
    return np.random.default_rng([int(seed), int(index)])


def sample_object(kind: str, rng: np.random.Generator) -> ObjectSpec:
    """Draw an object of ``kind`` with dimensions from the documented ranges."""
    if kind == "cuboid":
        a, b = rng.uniform(*CUBOID_SHORT, size=2)
        return ObjectSpec.cuboid(a, b, rng.uniform(*CUBOID_LONG))
    if kind == "cylinder":
        return ObjectSpec.cylinder(rng.uniform(*CYLINDER_RADIUS), rng.uniform(*CYLINDER_HEIGHT))
    if kind == "bottle":
        return ObjectSpec.bottle()
    raise ValueError(f"Unknown object kind {kind!r}; valid kinds: {OBJECT_KINDS}")


def lying_rotation(spec: ObjectSpec, rng: np.random.Generator) -> np.ndarray:
    """A random non-upright resting orientation: the up axis horizontal, on a random side, random
    yaw. Returns ``R_WO``, shape (3, 3)."""
    up = spec.upright_axes_O()[0]
    axis = int(np.argmax(np.abs(up)))
    # Tip the up axis down to horizontal about one of the two other body axes, either way.
    tip_axis = np.eye(3)[rng.choice([k for k in range(3) if k != axis])]
    tip = Rotation.from_rotvec(tip_axis * rng.choice([-0.5, 0.5]) * np.pi)
    spin = Rotation.from_rotvec(up * rng.integers(0, 4) * 0.5 * np.pi)  # which side lies down
    yaw = Rotation.from_euler("z", rng.uniform(0.0, 2.0 * np.pi))
    return (yaw * tip * spin).as_matrix()


def lying_pose(spec: ObjectSpec, yaw_deg: float, xy: Sequence[float]) -> np.ndarray:
    """Pose ``X_WO`` of an object tipped onto its side (body x turned 90 degrees), rotated by
    ``yaw_deg`` [deg] about world z, resting on the table at ``xy`` [m]: a hand-made fallen pose."""
    R = Rotation.from_euler("z", yaw_deg, degrees=True) * Rotation.from_euler("x", 90, degrees=True)
    return resting_pose_on_table(spec, R.as_matrix(), xy, TABLE_Z)


def footprint_radius(spec: ObjectSpec) -> float:
    """Radius of a circle around the object's centre that covers it lying down [m]."""
    return 0.5 * float(np.linalg.norm(np.sort(spec.extents)[1:]))


def sample_scene(
    kinds: Sequence[str], rng: np.random.Generator, max_tries: int = 1000
) -> list[PlacedObject]:
    """Draw one fallen scene holding one object of each of ``kinds``, not overlapping.

    Raises:
        ValueError: For an unknown kind, or if the objects cannot be placed apart.
    """
    specs = [sample_object(k, rng) for k in kinds]
    rotations = [lying_rotation(spec, rng) for spec in specs]
    radii = [footprint_radius(spec) for spec in specs]
    for _ in range(max_tries):
        xys: list[np.ndarray] = []
        for r in radii:
            xy = np.array([rng.uniform(*REGION_X), rng.uniform(*REGION_Y)])
            if any(
                np.linalg.norm(xy - c) < r + rc + CLEARANCE
                for c, rc in zip(xys, radii[: len(xys)], strict=True)
            ):
                break
            xys.append(xy)
        if len(xys) == len(specs):
            return [
                PlacedObject(spec, resting_pose_on_table(spec, R, xy, TABLE_Z))
                for spec, R, xy in zip(specs, rotations, xys, strict=True)
            ]
    raise ValueError(f"could not place {len(specs)} objects apart in the region")
