"""Objects as meshes: the vendored YCB scans and the primitives, with their resting poses and
pivot graphs (:mod:`reorient.geometry.stable`).

Every object is described the same way: a watertight mesh in its body frame O (origin at the
centre of its axis-aligned box, +z its canonical upright for the YCB objects: their YCB frame, cap
or opening up), its mass, the body axes any of which pointing up counts as upright, and (for the
scans) the convex collision parts made once by ``scripts/prepare_ycb.py``. The primitives and the
bottle are built from :class:`~reorient.geometry.objects.ObjectSpec`, so the resting poses and the
pivot graph of any object come from one code path.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, cached_property, lru_cache
from pathlib import Path

import numpy as np
import trimesh

from reorient import assets
from reorient.geometry.objects import (
    MESH_KINDS,
    YCB_KINDS,
    ObjectSpec,
    bottle_mesh,
    object_mesh,
    upright_axes,
)
from reorient.geometry.stable import PivotGraph, StablePose, pivot_graph, stable_poses

#: Segments around a primitive cylinder's mesh (its hull then has that many side facets).
CYLINDER_SECTIONS = 48


@dataclass(frozen=True, eq=False)
class MeshObject:
    """An object to reorient, as a mesh.

    Attributes:
        kind: Its kind name (``sugar_box``, ``cuboid``, ...).
        mesh: Watertight mesh in the body frame O [m].
        mass: Mass [kg].
        up_axes_O: Body axes any of which pointing up counts as upright, shape (k, 3).
        collision_parts: Convex collision meshes (files), empty for the primitives.
    """

    kind: str
    mesh: trimesh.Trimesh
    mass: float
    up_axes_O: np.ndarray
    collision_parts: tuple[Path, ...] = field(default=())

    @cached_property
    def stable_poses(self) -> list[StablePose]:
        """Its resting poses, most probable first (uniform density)."""
        return stable_poses(self.mesh)

    @cached_property
    def graph(self) -> PivotGraph:
        """Its pivot graph between resting poses."""
        return pivot_graph(self.mesh, self.up_axes_O)

    def resting_pose(self, R_WO: np.ndarray) -> StablePose:
        """The resting pose of the graph nearest to orientation ``R_WO``: the one whose face
        normal is nearest to world -z seen in the body frame."""
        down_O = np.asarray(R_WO, dtype=float)[:3, :3].T @ np.array([0.0, 0.0, -1.0])
        return max(self.graph.poses, key=lambda p: float(p.normal_O @ down_O))


def primitive_object(spec: ObjectSpec) -> MeshObject:
    """A :class:`MeshObject` of a cuboid, cylinder or the bottle (its scan)."""
    if spec.kind == "cuboid":
        mesh = trimesh.creation.box(spec.extents)
    elif spec.kind == "cylinder":
        r, h = spec.size
        mesh = trimesh.creation.cylinder(radius=r, height=h, sections=CYLINDER_SECTIONS)
    else:
        mesh = bottle_mesh()
    parts = tuple(assets.bottle_collision_parts()) if spec.kind == "bottle" else ()
    return MeshObject(spec.kind, mesh, spec.mass, upright_axes(spec.kind, spec.extents), parts)


@cache
def ycb_objects() -> dict[str, Path]:
    """The vendored YCB objects beyond the bottle: kind -> folder (``data/ycb/<id>/``)."""
    return {kind: a.mesh.parent for kind, a in assets.ycb_assets().items()}


@cache
def ycb_object(kind: str) -> MeshObject:
    """A vendored YCB object by kind (the scans beyond the bottle, and the bottle itself: the YCB
    mustard bottle), loaded once per process.

    Raises:
        ValueError: For a kind that is not vendored (the valid ones are listed).
    """
    if kind == "bottle":
        return primitive_object(ObjectSpec.bottle())
    if kind not in YCB_KINDS:
        raise ValueError(f"Unknown YCB object {kind!r}; vendored: {', '.join(MESH_KINDS)}")
    spec = ObjectSpec.scan(kind)
    parts = assets.ycb_assets()[kind].collision_parts
    return MeshObject(kind, object_mesh(kind), spec.mass, spec.upright_axes_O(), parts)


@lru_cache(maxsize=64)
def mesh_object(spec: ObjectSpec) -> MeshObject:
    """The :class:`MeshObject` of any object: a scan's (:func:`ycb_object`, the bottle's
    included), or a primitive's (:func:`primitive_object`); the last few primitives are kept, so
    that a scene's pivots do not compute an object's resting poses again."""
    return ycb_object(spec.kind) if spec.kind in MESH_KINDS else primitive_object(spec)
