"""The object model: one per object, built the same way for every kind (:class:`ObjectModel`).

Every object is described the same way: a watertight mesh in its body frame O (origin at the
centre of its axis-aligned box; a primitive's built from its dimensions, a scan's the vendored
mesh, +z its YCB frame's: cap or opening up), its mass, the body axes any of which pointing up
counts as upright, its symmetry about the up axis, whether its section about that axis is round,
and (for the scans) the convex collision parts made once by ``scripts/prepare_ycb.py``. Its
resting poses and pivot graph (:mod:`reorient.geometry.stable`), its planning box
(:func:`reorient.geometry.objects.object_box`, whose points are tested against the table) and
its grasp-raise limit (:meth:`ObjectModel.grasp_raise_limit`) come from that one description.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, cached_property, lru_cache
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial.transform import Rotation

from reorient import assets
from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import (
    CUBE_RATIO,
    MESH_KINDS,
    ObjectSpec,
    object_mesh,
    upright_axes,
    upright_either_way,
)
from reorient.geometry.stable import PivotGraph, StablePose, pivot_graph, stable_poses

#: Segments around a primitive cylinder's mesh (its hull then has that many side facets).
CYLINDER_SECTIONS = 48
#: A section about the up axis that fills less than this share of its smallest bounding rectangle
#: is round (a circle or an ellipse fills pi / 4 = 0.785 of it, a rectangle 1; measured on the
#: vendored scans: the bottle 0.82 and the soup can 0.79 round, the bleach cleanser 0.88, the
#: potted meat can 0.94 and the boxes 0.97-0.99 flat-sided).
ROUND_FILL = 0.85
#: Largest distance of a scan's turned vertices from its surface for the turn to be a symmetry
#: [m] (scan noise and small asymmetries such as a label's relief are below it).
SYMMETRY_TOL = 0.003
#: A half turn that moves the surface by at most this (90th percentile) looks alike to a depth
#: camera [m]: about a pixel of the overhead camera on the table (3.2 mm) plus its noise.
LOOK_ALIKE_TOL = 0.004
#: Surface points sampled to measure it.
LOOK_ALIKE_SAMPLES = 20_000
#: Largest raise of a slip grasp above the axis of a round section lying across the grasp [m]:
#: pads above its axis squeeze it down and out of the grasp.
ROUND_GRASP_RAISE = 0.003
#: A slip grasp on a flat side keeps the tcp at least this far below the top face [m] (the pads
#: reach 9 mm above the tcp).
GRASP_PAD_DEPTH = 0.011


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """An object to reorient, as a model (see the module docstring).

    Attributes:
        kind: Its kind name (``sugar_box``, ``cuboid``, ...).
        mesh: Watertight mesh in the body frame O [m].
        mass: Mass [kg].
        up_axes_O: Body axes any of which pointing up counts as upright, shape (k, 3).
        collision_parts: Convex collision meshes (files), empty for the primitives.
        spec: The object it models.
    """

    kind: str
    mesh: trimesh.Trimesh
    mass: float
    up_axes_O: np.ndarray
    collision_parts: tuple[Path, ...] = field(default=())
    spec: ObjectSpec | None = None

    @cached_property
    def stable_poses(self) -> list[StablePose]:
        """Its resting poses, most probable first (uniform density)."""
        return stable_poses(self.mesh)

    @cached_property
    def graph(self) -> PivotGraph:
        """Its pivot graph between its resting poses (:attr:`stable_poses`, computed once)."""
        return pivot_graph(self.mesh, self.up_axes_O, poses=self.stable_poses)

    def resting_pose(self, R_WO: np.ndarray) -> StablePose:
        """The resting pose of the graph nearest to orientation ``R_WO``: the one whose face
        normal is nearest to world -z seen in the body frame."""
        down_O = np.asarray(R_WO, dtype=float)[:3, :3].T @ np.array([0.0, 0.0, -1.0])
        return max(self.graph.poses, key=lambda p: float(p.normal_O @ down_O))

    @cached_property
    def section_fill(self) -> float:
        """The share of its smallest bounding rectangle that its outline seen along its first up
        axis fills (see ``ROUND_FILL``)."""
        up = self.up_axes_O[0]
        e1 = np.cross(up, np.eye(3)[int(np.argmin(np.abs(up)))])
        e1 /= np.linalg.norm(e1)
        pts = np.asarray(self.mesh.vertices) @ np.column_stack([e1, np.cross(up, e1)])
        hull = pts[ConvexHull(pts).vertices]
        area = ConvexHull(hull).volume
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        best = np.inf  # the smallest bounding rectangle has a side along a hull edge
        for d in edges / np.linalg.norm(edges, axis=1, keepdims=True):
            q = hull @ np.column_stack([d, [-d[1], d[0]]])
            best = min(best, float(np.ptp(q[:, 0]) * np.ptp(q[:, 1])))
        return float(area / best)

    @property
    def is_round(self) -> bool:
        """Whether its section about its up axis is round (``ROUND_FILL``)."""
        return self.section_fill < ROUND_FILL

    @cached_property
    def yaw_symmetry(self) -> int:
        """The order of its symmetry about its first up axis: 0 for any turn (a cylinder), n for
        the turns by multiples of 360 / n deg (a box: 2, or 4 for a square section; a scan: the
        largest of 4 and 2 whose turn moves no vertex farther than ``SYMMETRY_TOL`` from its
        surface, else 1)."""
        ext = np.abs(np.asarray(self.mesh.extents))
        if self.spec is not None and self.spec.shape == "cylinder":
            return 0
        if self.spec is not None and self.spec.shape == "box":
            across = np.sort(ext[np.abs(self.up_axes_O[0]) < 0.5])
            return 4 if across[1] <= CUBE_RATIO * across[0] else 2
        verts = np.asarray(self.mesh.vertices)
        tree = cKDTree(verts)
        for n in (4, 2):
            turned = Rotation.from_rotvec(self.up_axes_O[0] * 2.0 * np.pi / n).apply(verts)
            if np.quantile(tree.query(turned)[0], 0.99) <= SYMMETRY_TOL:
                return n
        return 1

    @property
    def upright_either_way(self) -> bool:
        """Whether its first up axis counts upside down too (a box, a cylinder)."""
        return upright_either_way(self.up_axes_O)

    def symmetry_rotations_O(self) -> list[np.ndarray]:
        """Its symmetries as body-frame rotations (the finite ones; a cylinder's turns about its
        axis are handled by the errors themselves): the turns about its up axis
        (:attr:`yaw_symmetry`), each also flipped end for end about a perpendicular body axis
        where its upright axes come both ways (a box, a cylinder)."""
        up = self.up_axes_O[0]
        n = max(self.yaw_symmetry, 1)
        turns = [Rotation.from_rotvec(up * 2.0 * np.pi * k / n).as_matrix() for k in range(n)]
        if self.upright_either_way:
            flip = Rotation.from_rotvec(np.pi * np.eye(3)[int(np.argmin(np.abs(up)))]).as_matrix()
            turns += [T @ flip for T in turns]
        return turns

    @cached_property
    def look_alike_turns_O(self) -> tuple[np.ndarray, ...]:
        """The half turns about its body axes that a depth camera cannot tell from no turn: those
        that move its surface by at most ``LOOK_ALIKE_TOL`` (the 90th percentile of the turned
        surface's distance from the surface), as body-frame rotations. The soup can upside down
        (every half turn) and the sugar box turned over onto its other broad face look alike;
        only colour tells them apart, and the simulator's scans have none."""
        points, _ = trimesh.sample.sample_surface_even(self.mesh, LOOK_ALIKE_SAMPLES, seed=0)
        tree = cKDTree(points)
        out = []
        for axis in np.eye(3):
            turn = Rotation.from_rotvec(np.pi * axis).as_matrix()
            if np.quantile(tree.query(points @ turn.T)[0], 0.9) <= LOOK_ALIKE_TOL:
                out.append(turn)
        return tuple(out)

    def grasp_raise_limit(self, box: OrientedBox) -> float:
        """How far above mid-thickness a slip grasp may sit to keep a turning object off the palm
        [m], for the object with planning box ``box``: up to ``GRASP_PAD_DEPTH`` below the top of
        a flat side; only ``ROUND_GRASP_RAISE`` where a round section (:attr:`is_round`) lies
        across the grasp (its up axis nearer horizontal than vertical), since pads above its axis
        squeeze it down and out of the grasp. A round object standing or upside down (a can, the
        bottle on its cap) is closed across its straight sides and takes the flat limit: held to
        the round limit there the palm sat inside the standing cans (docs/history.md, "The
        scans' grasp raised as far as the palm needs"); so are the flat-sided scans."""
        up_W = box.R_WB @ self.up_axes_O[0]  # the box's axes are the body's (object_box)
        if self.is_round and abs(up_W[2]) < np.sqrt(0.5):
            return ROUND_GRASP_RAISE
        thickness = float(np.ptp(box.vertices[:, 2]))  # the grasp comes from above
        return max(0.0, 0.5 * thickness - GRASP_PAD_DEPTH)


def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Smallest rotation taking unit vector ``a`` to unit vector ``b``, shape (3, 3)."""
    v = np.cross(a, b)
    s, c = np.linalg.norm(v), float(a @ b)
    if s < 1e-12:  # parallel; the caller folds antiparallel axes away
        return np.eye(3)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]) / s
    ang = np.arctan2(s, c)
    return np.eye(3) + np.sin(ang) * K + (1.0 - np.cos(ang)) * K @ K


def symmetric_error_W(obj: ObjectSpec, R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """World-frame orientation error ``R_a R_b^T`` between two orientations of ``obj``, its
    symmetry removed: the smallest error over the symmetric copies ``R_a S`` (its model's
    :meth:`ObjectModel.symmetry_rotations_O`), or for a shape that any turn about its axis leaves
    the same (a cylinder) the swing between the two axes (folded end for end where it is upright
    either way). The one definition of an error about the up axis: the judge's pose errors and
    the perception's estimate errors."""
    R_a = np.asarray(R_a, dtype=float)[:3, :3]
    R_b = np.asarray(R_b, dtype=float)[:3, :3]
    model = object_model(obj)
    if model.yaw_symmetry == 0:
        a_O = model.up_axes_O[0]
        u_a, u_b = R_a @ a_O, R_b @ a_O
        if u_a @ u_b < 0.0 and model.upright_either_way:  # an end-for-end flip is a symmetry
            u_a = -u_a
        # The symmetric copy of R_a closest to R_b is swing(u_b -> u_a) R_b.
        return _swing(u_b / np.linalg.norm(u_b), u_a / np.linalg.norm(u_a))
    errors = [R_a @ S @ R_b.T for S in model.symmetry_rotations_O()]
    return max(errors, key=lambda E: float(np.trace(E)))  # the largest trace: the least angle


def symmetric_angle_deg(obj: ObjectSpec, R_a: np.ndarray, R_b: np.ndarray) -> float:
    """The angle of :func:`symmetric_error_W` [deg], in [0, 180]."""
    E = symmetric_error_W(obj, R_a, R_b)
    return float(np.degrees(np.arccos(np.clip(0.5 * (np.trace(E) - 1.0), -1.0, 1.0))))


def _model(spec: ObjectSpec) -> ObjectModel:
    """The :class:`ObjectModel` of ``spec``: its mesh from its shape (a box, a cylinder of
    ``CYLINDER_SECTIONS`` segments, or its kind's scan), its kind's collision parts."""
    if spec.shape == "box":
        mesh = trimesh.creation.box(spec.extents)
    elif spec.shape == "cylinder":
        r, h = spec.size
        mesh = trimesh.creation.cylinder(radius=r, height=h, sections=CYLINDER_SECTIONS)
    else:
        mesh = object_mesh(spec.kind)
    up = upright_axes(spec.kind, spec.extents)
    return ObjectModel(spec.kind, mesh, spec.mass, up, spec.info.collision_parts, spec)


@cache
def ycb_objects() -> dict[str, Path]:
    """The vendored YCB objects beyond the bottle: kind -> folder (``data/ycb/<id>/``)."""
    return {kind: a.mesh.parent for kind, a in assets.ycb_assets().items()}


@cache
def ycb_object(kind: str) -> ObjectModel:
    """The model of a vendored scan by kind (the YCB objects, the mustard bottle included),
    loaded once per process.

    Raises:
        ValueError: For a kind that is not a scan (the valid ones are listed).
    """
    if kind not in MESH_KINDS:
        raise ValueError(f"Unknown YCB object {kind!r}; vendored: {', '.join(MESH_KINDS)}")
    return _model(ObjectSpec.scan(kind))


@lru_cache(maxsize=64)
def object_model(spec: ObjectSpec) -> ObjectModel:
    """The :class:`ObjectModel` of any object; a scan's is loaded once per process, and the last
    few primitives are kept, so that a scene's pivots do not compute an object's resting poses
    again."""
    vendored = spec.is_mesh and not spec.is_seen_hull  # a seen shape is no file to load
    return ycb_object(spec.kind) if vendored else _model(spec)


#: The names these were known by before the model had its own name.
MeshObject = ObjectModel
mesh_object = object_model
