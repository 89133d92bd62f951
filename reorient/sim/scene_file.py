"""Explicit scenes from a JSON file, for ``python -m reorient evaluate --scene FILE``.

The file holds a list of scenes, each a list of objects with their kind, dimensions, position and
orientation::

    {
      "scenes": [
        {"objects": [
          {"kind": "cuboid", "dimensions": [0.05, 0.06, 0.15],
           "position": [0.50, 0.10], "orientation": [0.7071068, 0.7071068, 0.0, 0.0]},
          {"kind": "cylinder", "dimensions": [0.025, 0.14],
           "position": [0.45, -0.20, 0.025], "orientation": [0.7071068, 0.0, 0.7071068, 0.0]},
          {"kind": "bottle", "position": [0.55, 0.35], "orientation": [0.7071068, 0.7071068, 0, 0]}
        ]}
      ]
    }

Keys of an object:

- ``kind``: ``cuboid``, ``cylinder``, ``bottle`` or another vendored YCB scan (``sugar_box``,
  ...: ``reorient.geometry.objects.YCB_KINDS``);
- ``dimensions`` [m]: a cuboid's full side lengths ``[x, y, z]`` along its body axes, a cylinder's
  ``[radius, height]`` (axis along body z); the bottle and the other scans take none;
- ``position`` [m]: the body origin in the world frame (the robot base on the table top, see
  ``docs/conventions.md``), either ``[x, y]``, and the object is lowered until its lowest point
  touches the table, or ``[x, y, z]`` as given;
- ``orientation``: the unit quaternion ``[w, x, y, z]`` (scalar first) of ``R_WO``;
- ``unknown`` (optional, default false): true hides the object's kind from the robot, which plans
  from what its cameras see of it (``--perception depth``; :mod:`reorient.perception.hull`).

Each object must stand on the table, clear of the robot and of the other objects; a file that
breaks one of these rules is refused, naming the scene, the object and the rule:

- on the table: its footprint (:func:`reorient.geometry.footprint.footprint`, the outline of its
  planning box seen from above, for the pose as resolved above) lies entirely on the table top
  ``TABLE_X`` x ``TABLE_Y`` (:mod:`reorient.sim.scene`, +-0.95 m around the base), and with a
  given ``z`` its lowest point is at most ``MAX_SINK`` (5 mm) below the table top and at most
  ``MAX_DROP`` (0.3 m) above it;
- clear of the robot base: its footprint is at least ``MIN_GAP`` (5 mm) from the base's footprint
  ``BASE_FOOTPRINT_X`` x ``BASE_FOOTPRINT_Y``;
- not overlapping the other objects of its scene: the footprints of any two may touch, or
  overlap by at most ``MAX_OVERLAP`` (1 mm: objects lying against each other, whose outlines
  meet to within a millimetre), but no deeper (:func:`reorient.geometry.footprint.
  polygon_overlap`); random scenes keep ``--min-gap`` (by default 20 mm,
  :data:`reorient.sim.sampling.CLEARANCE`).

Each scene is settled under gravity before anything moves, as random scenes are, so a pose that is
slightly above the table (up to ``MAX_DROP``), slightly in it (up to ``MAX_SINK``) or not at rest is
fine. :func:`write_scene_file` writes scenes in the same format (e.g. random ones from
:func:`reorient.sim.sampling.sample_scene`, to edit by hand).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from reorient.geometry.footprint import footprint, inside, polygon_gap, polygon_overlap, rectangle
from reorient.geometry.objects import (
    ALL_KINDS,
    KINDS,
    ObjectSpec,
    lowest_point_height,
    resting_pose_on_table,
)
from reorient.sim.sampling import PlacedObject
from reorient.sim.scene import BASE_FOOTPRINT_X, BASE_FOOTPRINT_Y, TABLE_X, TABLE_Y, TABLE_Z

#: Keys an object may have; ``dimensions`` is required except for the scans.
OBJECT_KEYS = ("kind", "dimensions", "position", "orientation", "unknown")
#: How far a quaternion's norm may be from 1 before the file is rejected (it is then normalised).
QUATERNION_NORM_TOL = 1e-3
#: Smallest gap between an object's footprint and the robot base's [m]: closer is refused.
MIN_GAP = 0.005
#: Deepest overlap of two objects' footprints accepted [m]: objects may touch (lie against each
#: other), their outlines meeting to within this, but not overlap further.
MAX_OVERLAP = 0.001
#: How far an object's lowest point may start below the table top [m] (a pose given in 3-D; the
#: settling pushes it out).
MAX_SINK = 0.005
#: How far an object's lowest point may start above the table top [m] (a pose given in 3-D; it
#: drops onto the table while the scene settles).
MAX_DROP = 0.3
_BASE = rectangle(BASE_FOOTPRINT_X, BASE_FOOTPRINT_Y)


def _span(lo_hi: tuple[float, float]) -> str:
    return f"{lo_hi[0]:.2f}..{lo_hi[1]:.2f}"


class SceneFileError(ValueError):
    """A scene file that cannot be read; the message names the file, the place and the problem."""


def _numbers(value: Any, where: str, lengths: Sequence[int], what: str) -> list[float]:
    ok = isinstance(value, list) and len(value) in lengths
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not all(math.isfinite(v) for v in value):
        n = " or ".join(str(k) for k in lengths)
        raise SceneFileError(
            f"{where}: expected {what}, a list of {n} finite numbers, got {value!r}"
        )
    return [float(v) for v in value]


def _object(entry: Any, where: str) -> PlacedObject:
    if not isinstance(entry, dict):
        raise SceneFileError(f"{where}: expected an object {{...}}, got {entry!r}")
    unknown = sorted(set(entry) - set(OBJECT_KEYS))
    if unknown:
        raise SceneFileError(f"{where}: unknown key(s) {unknown}; valid keys: {list(OBJECT_KEYS)}")
    missing = [k for k in ("kind", "position", "orientation") if k not in entry]
    if missing:
        raise SceneFileError(f"{where}: missing key(s) {missing}")
    kind = entry["kind"]
    if not isinstance(kind, str) or kind not in ALL_KINDS:
        raise SceneFileError(f"{where}.kind: unknown kind {kind!r}; valid kinds: {ALL_KINDS}")
    names = KINDS[kind].dimensions
    if not names:
        if entry.get("dimensions") is not None:
            raise SceneFileError(
                f"{where}.dimensions: the {kind} is a vendored YCB scan and takes no dimensions"
            )
        spec = ObjectSpec.scan(kind)
    else:
        listed = "[" + ", ".join(names) + "]"
        if "dimensions" not in entry:
            raise SceneFileError(f"{where}: a {kind} needs dimensions {listed} [m]")
        dims = _numbers(entry["dimensions"], f"{where}.dimensions", [len(names)], listed + " [m]")
        if min(dims) <= 0.0:
            raise SceneFileError(f"{where}.dimensions: sizes must be positive, got {dims}")
        spec = ObjectSpec(kind, tuple(dims))
    position = _numbers(entry["position"], f"{where}.position", [2, 3], "[x, y] or [x, y, z] [m]")
    quat = np.array(_numbers(entry["orientation"], f"{where}.orientation", [4], "[w, x, y, z]"))
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > QUATERNION_NORM_TOL:
        raise SceneFileError(
            f"{where}.orientation: a unit quaternion [w, x, y, z] has norm 1, this one {norm:.4f}"
        )
    R_WO = Rotation.from_quat(quat / norm, scalar_first=True).as_matrix()
    if len(position) == 2:
        X_WO = resting_pose_on_table(spec, R_WO, position, TABLE_Z)
    else:
        X_WO = np.eye(4)
        X_WO[:3, :3], X_WO[:3, 3] = R_WO, position
    _check_placement(spec, X_WO, where)
    hidden = entry.get("unknown", False)
    if not isinstance(hidden, bool):
        raise SceneFileError(f"{where}.unknown: true or false, got {hidden!r}")
    return PlacedObject(spec, X_WO, hidden)


def _check_placement(spec: ObjectSpec, X_WO: np.ndarray, where: str) -> None:
    """Refuse an object that is not on the table or stands on the robot base."""
    height = lowest_point_height(spec, X_WO, TABLE_Z)
    if height < -MAX_SINK:
        raise SceneFileError(
            f"{where}.position: its lowest point is {-1e3 * height:.1f} mm below the table top "
            f"(z = {TABLE_Z:g} m); at most {1e3 * MAX_SINK:.0f} mm is allowed"
        )
    if height > MAX_DROP:
        raise SceneFileError(
            f"{where}.position: its lowest point is {height:.3f} m above the table top "
            f"(z = {TABLE_Z:g} m); at most {MAX_DROP:g} m is allowed"
        )
    fp = footprint(spec, X_WO)
    if not inside(fp, TABLE_X, TABLE_Y):
        lo, hi = fp.min(axis=0), fp.max(axis=0)
        raise SceneFileError(
            f"{where}: not on the table: its footprint spans x {lo[0]:.3f}..{hi[0]:.3f}, "
            f"y {lo[1]:.3f}..{hi[1]:.3f} m, the table top x {_span(TABLE_X)}, "
            f"y {_span(TABLE_Y)} m"
        )
    gap = polygon_gap(fp, _BASE)
    if gap < MIN_GAP:
        raise SceneFileError(
            f"{where}: on the robot base: its footprint is within {1e3 * MIN_GAP:.0f} mm of the "
            f"base's (x {_span(BASE_FOOTPRINT_X)}, y {_span(BASE_FOOTPRINT_Y)} m; "
            f"gap {1e3 * gap:.1f} mm)"
        )


def _check_apart(placed: Sequence[PlacedObject], where: str) -> None:
    """Refuse two objects of one scene whose footprints overlap by more than ``MAX_OVERLAP``."""
    prints = [footprint(p.spec, p.X_WO) for p in placed]
    for j in range(len(prints)):
        for k in range(j):
            depth = polygon_overlap(prints[j], prints[k])
            if depth > MAX_OVERLAP:
                raise SceneFileError(
                    f"{where}.objects[{j}]: overlaps objects[{k}] by {1e3 * depth:.1f} mm "
                    f"(footprints); objects may touch, overlapping by at most "
                    f"{1e3 * MAX_OVERLAP:.0f} mm"
                )


def parse_scenes(doc: Any, source: str = "scene file") -> list[list[PlacedObject]]:
    """Scenes from an already-parsed JSON document (see the module docstring for the format).

    Raises:
        SceneFileError: Naming ``source``, the scene and object index, and what is wrong.
    """
    if not isinstance(doc, dict) or "scenes" not in doc:
        raise SceneFileError(f'{source}: expected a JSON object with a "scenes" list at the top')
    scenes = doc["scenes"]
    if not isinstance(scenes, list) or not scenes:
        raise SceneFileError(f'{source}: "scenes" must be a non-empty list')
    out = []
    for i, scene in enumerate(scenes):
        where = f"{source}: scenes[{i}]"
        if not isinstance(scene, dict) or not isinstance(scene.get("objects"), list):
            raise SceneFileError(f'{where}: expected {{"objects": [...]}}, got {scene!r}')
        if not scene["objects"]:
            raise SceneFileError(f"{where}.objects: a scene needs at least one object")
        placed = [_object(o, f"{where}.objects[{j}]") for j, o in enumerate(scene["objects"])]
        _check_apart(placed, where)
        out.append(placed)
    return out


def load_scene_file(path: str | Path) -> list[list[PlacedObject]]:
    """Read scenes from the JSON file at ``path``.

    Raises:
        SceneFileError: If the file is missing, not JSON, or not in the documented format.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise SceneFileError(f"{path}: cannot read the scene file ({err.strerror})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as err:
        raise SceneFileError(f"{path}: not valid JSON: {err}") from None
    return parse_scenes(doc, str(path))


def file_digest(path: str | Path) -> str:
    """SHA-256 of a scene file's bytes, recorded with a run so that a resume uses the same file."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def scene_to_dict(placed: Sequence[PlacedObject]) -> dict[str, Any]:
    """One scene in the file format, with full 3-D positions."""
    objects = []
    for p in placed:
        quat = Rotation.from_matrix(p.X_WO[:3, :3]).as_quat(scalar_first=True)
        entry: dict[str, Any] = {"kind": p.spec.kind}
        if not p.spec.is_mesh:
            entry["dimensions"] = [round(float(v), 6) for v in p.spec.size]
        entry["position"] = [round(float(v), 6) for v in p.X_WO[:3, 3]]
        entry["orientation"] = [round(float(v), 8) for v in quat]
        if p.unknown:
            entry["unknown"] = True
        objects.append(entry)
    return {"objects": objects}


def write_scene_file(scenes: Sequence[Sequence[PlacedObject]], path: str | Path) -> None:
    """Write scenes to ``path`` in the format :func:`load_scene_file` reads."""
    doc = {"scenes": [scene_to_dict(s) for s in scenes]}
    Path(path).write_text(json.dumps(doc, indent=1) + "\n")


__all__ = ["MAX_DROP", "MAX_OVERLAP", "MAX_SINK", "MIN_GAP", "OBJECT_KEYS", "SceneFileError",
           "file_digest", "load_scene_file", "parse_scenes", "scene_to_dict",
           "write_scene_file"]  # fmt: skip
