"""Seeded random fallen scenes: object sizes, resting faces, yaw and position on the table.

Scene ``i`` of a run with seed ``S`` is drawn from ``np.random.default_rng([S, i])`` alone, so it
is the same whatever the number of trials or workers.

Ranges (every grasp fits the 80 mm opening with a 10 mm margin):

- cuboid: the side along the pivot edge (the grasp width) uniform in ``CUBOID_WIDTH`` (30-70 mm),
  the lying height in ``CUBOID_HEIGHT`` (30-110 mm), the length in ``CUBOID_LENGTH`` (90-260
  mm) and at least ``LONG_RATIO`` times the other two, so that the long axis is the one to stand
  up; it lies on a face along its long axis, the height vertical. The seed report's cuboid
  (100 x 70 x 250 mm lying on its 70 x 250 face) is inside these ranges;
- cylinder: radius ``CYLINDER_RADIUS`` (15-35 mm), height ``CYLINDER_HEIGHT`` (90-220 mm),
  lying on its side (the report's: radius 30 mm, height 150 mm);
- the YCB scans (the bottle, 0.097 x 0.067 x 0.191 m, ``sugar_box``, ...): on one of their lying
  resting poses (up axis within ``LYING_TOL_DEG`` of horizontal), drawn with the poses' resting
  probabilities (:func:`lying_stable_poses`);
- yaw uniform in [0, 2 pi);
- position: the object's centre uniform by area over the annulus ``REGION_RADIUS`` (0.30-0.70 m
  from the robot base) at headings within ``REGION_HEADING_DEG`` (+-135 deg) of straight ahead
  (+x), the tables all around the robot; footprints (:func:`reorient.geometry.footprint.
  footprint`) at least ``min_gap`` apart (``CLEARANCE``, 20 mm, unless a crowded table asks for
  less: ``--min-gap``) and ``CLEARANCE`` from the robot base (rejection sampling);
- up to ``MAX_OBJECTS`` (6) objects per scene, a kind listed more than once giving that many
  objects of it (each drawn on its own).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from reorient.geometry.footprint import footprint, polygon_gap, polygon_overlap, rectangle
from reorient.geometry.mesh_object import mesh_object, ycb_object
from reorient.geometry.objects import ObjectSpec, object_kind, resting_pose_on_table
from reorient.geometry.stable import StablePose
from reorient.sim.scene import BASE_FOOTPRINT_X, BASE_FOOTPRINT_Y, TABLE_Z

#: Object centres: distance from the robot base [m] and largest heading from +x [deg].
REGION_RADIUS = (0.30, 0.70)
REGION_HEADING_DEG = 135.0
#: Minimum gap between object footprints (the default of ``min_gap``), and between a footprint
#: and the robot base [m].
CLEARANCE = 0.02
#: Most objects in one scene: six fallen objects (the longest 0.26 m) still fit the region apart.
MAX_OBJECTS = 6
CUBOID_WIDTH = (0.030, 0.070)
CUBOID_HEIGHT = (0.030, 0.110)
CUBOID_LENGTH = (0.090, 0.260)
#: A cuboid's length is at least this times its width and height.
LONG_RATIO = 1.2
CYLINDER_RADIUS = (0.015, 0.035)
CYLINDER_HEIGHT = (0.090, 0.220)
#: A resting pose is lying when its up axis is within this angle of horizontal [deg].
LYING_TOL_DEG = 30.0
#: How a random scene's objects lie at the start: ``lying`` (fallen on a side: the up axis
#: horizontal, one pivot of about 90 deg from upright) or ``stable`` (any resting pose, drawn by
#: its resting probability: upside down, flat and already upright included).
INITIAL_POSES = ("lying", "stable")


@dataclass(frozen=True, eq=False)
class PlacedObject:
    """An object and its initial pose ``X_WO`` (before settling), shape (4, 4). However it was
    placed, its rollout plans through its pivot graph, and a pose from which no graspable plan
    leads is ``unreachable`` (:func:`reorient.rollout.results.initial_pose_stats`). ``unknown``:
    the robot is not told its kind (``unknown:<kind>``), and plans from what it sees of it."""

    spec: ObjectSpec
    X_WO: np.ndarray
    unknown: bool = False


def scene_rng(seed: int, index: int) -> np.random.Generator:
    """The generator for scene ``index`` of a run with ``seed``."""
    return np.random.default_rng([int(seed), int(index)])


def sample_object(kind: str, rng: np.random.Generator, size_scale: float = 1.0) -> ObjectSpec:
    """Draw an object of ``kind`` with dimensions from the documented ranges.

    A cuboid's body axes are (x, y, z) = (width along the pivot edge, lying height, length).
    ``size_scale`` multiplies a cuboid's or cylinder's drawn dimensions (the randomisation factor
    of :mod:`reorient.sim.physics`; the draws themselves are the same); the bottle keeps its size.
    """
    s = float(size_scale)
    shape = object_kind(kind).shape
    if shape == "box":
        w, h = rng.uniform(*CUBOID_WIDTH), rng.uniform(*CUBOID_HEIGHT)
        lo = max(CUBOID_LENGTH[0], LONG_RATIO * max(w, h))
        return ObjectSpec(kind, (s * w, s * h, s * rng.uniform(lo, CUBOID_LENGTH[1])))
    if shape == "cylinder":
        r, h = rng.uniform(*CYLINDER_RADIUS), rng.uniform(*CYLINDER_HEIGHT)
        return ObjectSpec(kind, (s * r, s * h))
    return ObjectSpec.scan(kind)


def lying_stable_poses(kind: str) -> list[StablePose]:
    """A scan's lying resting poses (up axis within ``LYING_TOL_DEG`` of horizontal)."""
    obj = ycb_object(kind)
    up = obj.up_axes_O[0]
    tol = np.sin(np.radians(LYING_TOL_DEG))
    return [p for p in obj.stable_poses if abs(float((p.R_WO @ up)[2])) <= tol]


def _draw_pose(poses: Sequence[StablePose], rng: np.random.Generator) -> StablePose:
    """One of ``poses``, drawn by their resting probabilities (renormalised over them)."""
    weights = np.array([p.probability for p in poses])
    return poses[int(rng.choice(len(poses), p=weights / weights.sum()))]


def stable_rotation(spec: ObjectSpec, rng: np.random.Generator) -> np.ndarray:
    """A random resting orientation ``R_WO``, shape (3, 3): one of the object's resting poses
    (:mod:`reorient.geometry.stable`), drawn by its resting probability, at a random yaw."""
    pose = _draw_pose(mesh_object(spec).stable_poses, rng)
    yaw = Rotation.from_euler("z", rng.uniform(0.0, 2.0 * np.pi))
    return (yaw * Rotation.from_matrix(pose.R_WO)).as_matrix()


def lying_rotation(spec: ObjectSpec, rng: np.random.Generator) -> np.ndarray:
    """A random fallen orientation ``R_WO``, shape (3, 3): the up axis horizontal, random yaw.

    A box lies with its body y (the lying height of :func:`sample_object`) vertical, either way
    up; a cylinder on its side, any way round; a scan (the bottle included) on one of its lying
    resting poses, drawn by their resting probabilities.
    """
    yaw = Rotation.from_euler("z", rng.uniform(0.0, 2.0 * np.pi))
    if spec.is_mesh:
        pose = _draw_pose(lying_stable_poses(spec.kind), rng)
        return (yaw * Rotation.from_matrix(pose.R_WO)).as_matrix()
    if spec.shape == "box":
        tip = Rotation.from_euler("x", rng.choice([-0.5, 0.5]) * np.pi)  # body z horizontal
        return (yaw * tip).as_matrix()
    up = spec.upright_axes_O()[0]
    axis = int(np.argmax(np.abs(up)))
    # Tip the up axis down to horizontal about one of the two other body axes, either way.
    tip_axis = np.eye(3)[rng.choice([k for k in range(3) if k != axis])]
    tip = Rotation.from_rotvec(tip_axis * rng.choice([-0.5, 0.5]) * np.pi)
    spin = Rotation.from_rotvec(up * rng.integers(0, 4) * 0.5 * np.pi)  # which side lies down
    return (yaw * tip * spin).as_matrix()


def lying_pose(spec: ObjectSpec, yaw_deg: float, xy: npt.ArrayLike) -> np.ndarray:
    """Pose ``X_WO`` of an object tipped onto its side (body x turned 90 degrees), rotated by
    ``yaw_deg`` [deg] about world z, resting on the table at ``xy`` [m]: a hand-made fallen pose."""
    R = Rotation.from_euler("z", yaw_deg, degrees=True) * Rotation.from_euler("x", 90, degrees=True)
    return resting_pose_on_table(spec, R.as_matrix(), xy, TABLE_Z)


def sample_position(rng: np.random.Generator) -> np.ndarray:
    """An object centre uniform by area over the sampled region (annulus sector), (2,) [m]."""
    r0, r1 = REGION_RADIUS
    r = np.sqrt(rng.uniform(r0**2, r1**2))
    heading = np.deg2rad(rng.uniform(-REGION_HEADING_DEG, REGION_HEADING_DEG))
    return r * np.array([np.cos(heading), np.sin(heading)])


BASE_FOOTPRINT = rectangle(BASE_FOOTPRINT_X, BASE_FOOTPRINT_Y)


#: How two objects of :func:`sample_pair` lie: ``side`` (long sides parallel, one beside the
#: other: each one's grasp beside the other's flank) or ``end`` (on one line, end to end).
PAIR_LAYOUTS = ("side", "end")


def sample_pair(
    kinds: Sequence[str], rng: np.random.Generator, gap: float, layout: str = "side"
) -> list[PlacedObject]:
    """Two fallen objects lying ``gap`` [m] apart (their footprints' gap, 0: touching), parallel:
    the first at a random place and heading of the region (:func:`sample_position`, its long
    axis horizontal; a scan on one of its lying resting poses), the second beside it
    (``layout="side"``) or beyond its end (``"end"``), on the side toward the middle of the
    region (``REGION_RADIUS``). A crowded table's hardest case, which the sampler (random
    places, ``min_gap`` apart) seldom draws.

    Raises:
        ValueError: For other than two kinds, an unknown layout or a negative gap, or if no
            placement clear of the robot base is found.
    """
    if len(kinds) != 2 or layout not in PAIR_LAYOUTS or not gap >= 0.0:
        raise ValueError(
            f"a pair is two kinds, a layout in {PAIR_LAYOUTS} and a gap >= 0 m; got {list(kinds)}, "
            f"{layout!r}, {gap}"
        )
    specs = [sample_object(k, rng) for k in kinds]
    # A scan lies on one of its lying resting poses, its long axis along the pair's (as
    # lying_pose lays a primitive): tipped over by hand instead, the bottle rolls off its side
    # into its neighbour as the scene settles.
    scans = {
        i: _draw_pose(lying_stable_poses(s.kind), rng) for i, s in enumerate(specs) if s.is_mesh
    }
    mid_r = 0.5 * sum(REGION_RADIUS)

    def laid(i: int, yaw: float, xy: np.ndarray) -> np.ndarray:
        if i not in scans:
            return lying_pose(specs[i], yaw, xy)
        R = scans[i].R_WO
        up = R @ specs[i].upright_axes_O()[0]
        turn = yaw - 90.0 - np.degrees(np.arctan2(up[1], up[0]))  # lying_pose's up: yaw - 90
        R = Rotation.from_euler("z", turn, degrees=True).as_matrix() @ R
        return resting_pose_on_table(specs[i], R, xy, TABLE_Z)

    for _ in range(100):
        yaw = rng.uniform(0.0, 360.0)
        first = PlacedObject(specs[0], laid(0, yaw, sample_position(rng)))
        up = specs[0].upright_axes_W(first.X_WO)[0]  # the long axis, horizontal
        along = np.array([up[0], up[1]]) / np.linalg.norm(up[:2])
        away = along if layout == "end" else np.array([-along[1], along[0]])
        if (away @ first.X_WO[:2, 3]) * (np.linalg.norm(first.X_WO[:2, 3]) - mid_r) > 0.0:
            away = -away  # toward the middle of the region
        fp0 = footprint(first.spec, first.X_WO)
        lo, hi = 0.0, 0.6  # centre distance: overlapping at lo, far apart at hi
        for _ in range(40):  # bisection on the footprints' gap
            mid = 0.5 * (lo + hi)
            X = laid(1, yaw, first.X_WO[:2, 3] + mid * away)
            fp = footprint(specs[1], X)
            if polygon_overlap(fp0, fp) > 0.0 or polygon_gap(fp0, fp) < gap:
                lo = mid
            else:
                hi = mid
        second = PlacedObject(specs[1], laid(1, yaw, first.X_WO[:2, 3] + hi * away))
        prints = [fp0, footprint(specs[1], second.X_WO)]
        if all(polygon_gap(fp, BASE_FOOTPRINT) >= CLEARANCE for fp in prints):
            return [first, second]
    raise ValueError("could not place the pair clear of the robot base")


#: A scene's object written ``unknown:<kind>`` is an object of that kind whose kind the robot is
#: not told (:class:`PlacedObject`'s ``unknown``); it needs depth perception.
UNKNOWN_PREFIX = "unknown:"


def split_unknown(entry: str) -> tuple[str, bool]:
    """The kind of a scene's object entry, and whether the robot is not told it
    (``unknown:<kind>``)."""
    if entry.startswith(UNKNOWN_PREFIX):
        return entry[len(UNKNOWN_PREFIX) :], True
    return entry, False


def check_scene_args(kinds: Sequence[str], initial: str, min_gap: float) -> None:
    """Refuse what :func:`sample_scene` cannot draw, naming the valid choices."""
    if initial not in INITIAL_POSES:
        raise ValueError(f"Unknown initial poses {initial!r}; valid: {INITIAL_POSES}")
    if not 1 <= len(kinds) <= MAX_OBJECTS:
        raise ValueError(
            f"a scene holds 1 to {MAX_OBJECTS} objects, got {len(kinds)} ({', '.join(kinds)})"
        )
    if not (np.isfinite(min_gap) and min_gap >= 0.0):
        raise ValueError(f"min_gap must be a gap >= 0 m between footprints, got {min_gap}")


def sample_scene(
    kinds: Sequence[str],
    rng: np.random.Generator,
    max_tries: int = 1000,
    size_scale: float = 1.0,
    initial: str = "lying",
    min_gap: float = CLEARANCE,
) -> list[PlacedObject]:
    """Draw one fallen scene holding an object of each entry of ``kinds`` (a kind listed twice:
    two of it), their footprints at least ``min_gap`` [m] apart and ``CLEARANCE`` from the robot
    base; ``size_scale`` scales the primitives (see :func:`sample_object`), ``initial``
    (``INITIAL_POSES``) says how they lie. ``min_gap`` only accepts or rejects a placement: with
    ``CLEARANCE`` the scenes are those drawn before it was an option.

    Raises:
        ValueError: For an unknown kind or ``initial``, no kinds or more than ``MAX_OBJECTS``, a
            negative ``min_gap``, or if the objects cannot be placed apart.
    """
    check_scene_args(kinds, initial, min_gap)
    entries = [split_unknown(k) for k in kinds]
    specs = [sample_object(k, rng, size_scale) for k, _ in entries]
    turn = lying_rotation if initial == "lying" else stable_rotation
    rotations = [turn(spec, rng) for spec in specs]
    for _ in range(max_tries):
        placed: list[PlacedObject] = []
        prints: list[np.ndarray] = [BASE_FOOTPRINT]
        for spec, R, (_, unknown) in zip(specs, rotations, entries, strict=True):
            X = resting_pose_on_table(spec, R, sample_position(rng), TABLE_Z)
            fp = footprint(spec, X)
            base, others = prints[0], prints[1:]
            if polygon_gap(fp, base) < CLEARANCE or any(
                polygon_gap(fp, other) < min_gap for other in others
            ):
                break
            placed.append(PlacedObject(spec, X, unknown))
            prints.append(fp)
        if len(placed) == len(specs):
            return placed
    raise ValueError(f"could not place {len(specs)} objects apart in the region")
