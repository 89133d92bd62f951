"""Stable resting poses of a rigid object and the graph of pivots between them.

A scanned mesh's convex hull has hundreds to thousands of small facets (rounded edges, scan noise),
so the resting poses of ``trimesh.poses.compute_stable_poses`` come in bunches of nearly equal
normals, and two faces that a pivot joins are separated by a strip of facets along the rounded
edge rather than meeting at one hull edge. Planning needs the few real faces:

1. **Facet merging** (:func:`merge_facets`): hull faces are grown into regions from the largest
   face outwards, a face joining a region when its normal is within ``merge_deg`` of the
   region's seed and it shares an edge with it. Each region is a candidate face: its plane is the
   hull's support plane along the region's area-weighted normal.
2. **Stability** (:func:`stable_poses`): a face is a resting pose when the centre of mass projects
   into its contact polygon (the hull points within ``CONTACT_TOL`` of the plane) at least
   ``STABLE_MARGIN`` inside its border, which rejects the balanced-on-an-edge equilibria of a
   rounded strip. Each pose gets the probability mass of the trimesh poses whose normals fall in
   its region (trimesh estimates them from the quasi-static topple graph of the hull and the
   centre of mass), renormalised over the poses kept.
3. **Pivots** (:func:`pivot_graph`): the faces of the polytope cut out by all merged face planes
   are the simplified hull. Two resting faces A and B are joined by a pivot when they meet in an
   edge of that polytope, or when a strip of non-resting faces joins them whose normals are all
   perpendicular to the line where the planes of A and B meet (a rounded or bevelled edge). The
   pivot axis is that line (for a rounded edge it lies just outside the object, as the bottle's
   box edge does: :mod:`reorient.geometry.rolling` rolls the real object over its rim), its angle
   the angle between the two normals; its grasp closes along the axis, so it is *graspable*
   when the object's width along the axis fits the gripper with ``GRASP_MARGIN`` to spare.
   Where the line lies farther from the object than that (a turn about it would lift the object
   more than ``LIFT_TOL``: the mustard bottle's cap and sides, whose planes meet 34 mm outside its
   shoulder), the object rolls over the hull between the two faces instead, and the pivot
   ``rolls``; it is kept unless a resting face lies on the way (:func:`_faces_between`), where
   the object would come to rest first.
4. **Plans** (:meth:`PivotGraph.plan`): the fewest graspable pivots from a pose to an upright one,
   then the smallest total angle (Dijkstra, ``scipy.sparse.csgraph``); a pose with no such plan is
   *unreachable*: the gripper's limit, reported before anything moves.

All of it is in the object's body frame O; a pose's ``R_WO`` puts the object on the table
(``z = 0``) with that face down.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
import trimesh
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from reorient.geometry.edges import GRASP_MARGIN, GRASP_SLAB_DEPTH, GRIPPER_MAX_OPENING

#: trimesh's resting poses whose normals are within this angle of a more probable one's merge
#: into it [deg].
MERGE_DEG = 12.0
#: Hull points within this distance of a support plane touch the table there [m].
CONTACT_TOL = 0.001
#: Probabilities this close (relative) are equal when poses are ranked (see :func:`_ranked`).
PROB_TIE = 1e-9
#: The centre of mass must project at least this far inside the contact polygon [m].
STABLE_MARGIN = 0.002
#: The most a pivot's edge line may lift the object off the table while it turns [m]: it lies
#: outside a rounded edge by a fraction of the edge's radius (see :func:`_edge_lines`).
LIFT_TOL = 0.010
#: Normals within this angle count as parallel / perpendicular [deg].
ANGLE_TOL_DEG = 5.0
#: Dijkstra weight of one pivot; angles (at most pi each) only break ties between equal counts.
PIVOT_WEIGHT = 100.0


@dataclass(frozen=True)
class StablePose:
    """A face the object rests on.

    Attributes:
        index: Its index in the list of poses.
        normal_O: Outward unit normal of the face in O; it points straight down when resting.
        offset: Distance of the support plane from the origin of O along ``normal_O`` [m].
        polygon_O: The contact polygon's corners in O, shape (k, 3).
        probability: Its share of the resting probability (the poses' shares add up to 1).
        margin: How far inside the contact polygon the centre of mass projects [m].
    """

    index: int
    normal_O: np.ndarray
    offset: float
    polygon_O: np.ndarray
    probability: float
    margin: float

    @property
    def R_WO(self) -> np.ndarray:
        """An orientation that rests the object on this face (``normal_O`` to world -z), (3, 3);
        any turn about world z rests it too."""
        down = np.array([[0.0, 0.0, -1.0]])
        return Rotation.align_vectors(down, self.normal_O[None])[0].as_matrix()

    def X_WO(self, xy: npt.ArrayLike = (0.0, 0.0), table_z: float = 0.0) -> np.ndarray:
        """The pose resting on this face on a table at ``table_z``, origin above ``xy``, (4, 4)."""
        X = np.eye(4)
        X[:3, :3] = self.R_WO
        X[:2, 3] = np.asarray(xy, dtype=float)[:2]
        X[2, 3] = table_z + self.offset
        return X


@dataclass(frozen=True)
class Pivot:
    """A pivot from one resting face to another about the line where their planes meet.

    Attributes:
        source, target: Indices of the poses before and after.
        axis_O: Unit direction of the pivot edge in O.
        point_O: The point of the edge line nearest the centre of mass, in O [m].
        angle: The turn about the edge [rad] (the angle between the two normals).
        width: The object's width along the axis at its far end, what the fingers close
            across [m].
        graspable: Whether that width fits the gripper with ``GRASP_MARGIN`` to spare.
        rolls: Whether the two faces' planes meet away from the object (a turn about that line
            would lift it more than ``LIFT_TOL``), so that it rolls over the hull between them
            (:mod:`reorient.geometry.rolling`): the bottle from its cap over its shoulder.
    """

    source: int
    target: int
    axis_O: np.ndarray
    point_O: np.ndarray
    angle: float
    width: float
    graspable: bool
    rolls: bool = False


@dataclass
class PivotGraph:
    """Resting poses (nodes), pivots between them (directed edges) and the upright poses."""

    poses: list[StablePose]
    pivots: list[Pivot]
    upright: frozenset[int]
    _dist: np.ndarray = field(init=False, repr=False)
    _pred: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.poses)
        w = np.zeros((n, n))
        for p in self.pivots:
            if p.graspable:
                w[p.source, p.target] = PIVOT_WEIGHT + p.angle
        self._dist, self._pred = dijkstra(csr_matrix(w), return_predecessors=True)

    @property
    def undirected(self) -> set[frozenset[int]]:
        """The pairs of poses joined by a pivot (graspable or not)."""
        return {frozenset((p.source, p.target)) for p in self.pivots}

    def pivot(self, source: int, target: int) -> Pivot:
        """The pivot from ``source`` to ``target``."""
        for p in self.pivots:
            if (p.source, p.target) == (source, target):
                return p
        raise ValueError(f"no pivot from pose {source} to pose {target}")

    def plan(self, start: int, goals: Sequence[int] | None = None) -> list[Pivot] | None:
        """The fewest graspable pivots from pose ``start`` to one of ``goals`` (default: the
        upright poses), then the smallest total angle; ``[]`` if ``start`` is a goal, None if no
        goal can be reached (``unreachable``)."""
        goals = sorted(self.upright if goals is None else goals)
        if start in goals:
            return []
        if not goals:
            return None
        best = min(goals, key=lambda g: self._dist[start, g])
        if not np.isfinite(self._dist[start, best]):
            return None
        path = [best]
        while path[-1] != start:
            path.append(int(self._pred[start, path[-1]]))
        path.reverse()
        return [self.pivot(a, b) for a, b in itertools.pairwise(path)]

    def unreachable(self) -> list[int]:
        """The poses from which no upright pose can be reached by graspable pivots."""
        return [p.index for p in self.poses if self.plan(p.index) is None]

    def unreachable_mass(self) -> float:
        """The resting probability of the unreachable poses."""
        return float(sum(self.poses[i].probability for i in self.unreachable()))


def _plane_frame(n: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the plane normal to ``n``, shape (2, 3)."""
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(n, u)])


def _inside_margin(points_2d: np.ndarray, q: np.ndarray) -> tuple[float, np.ndarray | None]:
    """Signed distance of ``q`` inside the convex hull of ``points_2d`` (negative: outside), and
    the hull's corner indices (None if the points are degenerate: a line or a point)."""
    try:
        ch = ConvexHull(points_2d)
    except Exception:  # collinear contact points: an edge, no area to rest on
        return -np.inf, None
    # ConvexHull's equations: outward unit normals a, offsets b with a.x + b <= 0 inside.
    return float(-(ch.equations[:, :2] @ q + ch.equations[:, 2]).max()), ch.vertices


def stable_poses(
    mesh: trimesh.Trimesh,
    center_mass: npt.ArrayLike | None = None,
    merge_deg: float = MERGE_DEG,
) -> list[StablePose]:
    """The object's resting poses after facet merging, most probable first.

    Args:
        mesh: The object in its body frame O (watertight, or its hull is used all the same).
        center_mass: Its centre of mass in O [m] (default: the mesh's, uniform density).
        merge_deg: The facet-merging angle [deg].
    """
    com = np.asarray(mesh.center_mass if center_mass is None else center_mass, dtype=float)
    return _stable(mesh, com, merge_deg)


def resting_heights(mesh: trimesh.Trimesh, poses: Sequence[StablePose]) -> np.ndarray:
    """The object's height resting on each pose [m]: its extent along the face's normal, (n,)."""
    verts = np.asarray(mesh.vertices, dtype=float)
    return np.array([np.ptp(verts @ p.normal_O) for p in poses])


def _stable(mesh: trimesh.Trimesh, com: np.ndarray, merge_deg: float) -> list[StablePose]:
    verts = np.asarray(mesh.convex_hull.vertices)
    transforms, probs = trimesh.poses.compute_stable_poses(mesh, center_mass=com, n_samples=1)
    downs = np.array([np.asarray(T)[:3, :3].T @ [0.0, 0.0, -1.0] for T in transforms])  # in O
    cos_merge = np.cos(np.radians(merge_deg))
    left = list(_ranked(np.asarray(probs, dtype=float), downs))
    kept = []
    while left:  # the most probable pose left seeds a group of the poses near its normal
        seed = left[0]
        group = [k for k in left if downs[k] @ downs[seed] >= cos_merge]
        left = [k for k in left if k not in group]
        n = downs[seed] / np.linalg.norm(downs[seed])
        offset = float((verts @ n).max())
        touching = verts[verts @ n >= offset - CONTACT_TOL]
        frame = _plane_frame(n)
        margin, corners = _inside_margin(touching @ frame.T, frame @ com)
        if margin >= STABLE_MARGIN:  # not balanced on the edge of a rounded strip
            polygon = touching[corners] if corners is not None else touching
            kept.append((float(np.sum(np.asarray(probs)[group])), n, offset, polygon, margin))
    order = _ranked(np.array([t[0] for t in kept]), np.array([t[1] for t in kept]))
    kept = [kept[k] for k in order]
    total = sum(t[0] for t in kept)
    return [
        StablePose(rank, n, offset, polygon, p / total if total else 0.0, margin)
        for rank, (p, n, offset, polygon, margin) in enumerate(kept)
    ]


def _ranked(probs: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Indices of poses, most probable first; equal probabilities (within ``PROB_TIE``,
    relative) in the order of their normals (x, then y, then z, rounded to 1e-6).

    A symmetric shape's faces (a primitive cylinder's 48 sides) have probabilities equal up to
    the last bits, which differ between CPUs; ordered by them, the greedy merge formed other
    groups on another machine (a lying cylinder's pose came out with probability 0.041 on one
    CPU and 0.062 on another) and the pose indices changed."""
    if len(probs) == 0:
        return np.zeros(0, dtype=int)
    by_prob = np.argsort(-probs, kind="stable")
    p = probs[by_prob]
    gap = np.abs(np.diff(p)) > PROB_TIE * np.maximum(np.abs(p[:-1]), np.abs(p[1:]))
    tier = np.empty(len(p), dtype=int)
    tier[by_prob] = np.concatenate([[0], np.cumsum(gap)])
    n = np.round(normals, 6) + 0.0  # + 0.0: -0.0 sorts as 0.0
    return np.lexsort((n[:, 2], n[:, 1], n[:, 0], tier))


def pivot_graph(
    mesh: trimesh.Trimesh,
    up_axes_O: npt.ArrayLike,
    center_mass: npt.ArrayLike | None = None,
    merge_deg: float = MERGE_DEG,
    opening: float = GRIPPER_MAX_OPENING,
    upright_tol_deg: float = ANGLE_TOL_DEG,
    poses: Sequence[StablePose] | None = None,
) -> PivotGraph:
    """The resting poses and the pivots between them (see the module docstring).

    Args:
        mesh: The object in its body frame O.
        up_axes_O: Unit axes in O any of which pointing up counts as upright, shape (k, 3)
            (:func:`reorient.geometry.objects.upright_axes`).
        center_mass: Centre of mass in O [m] (default: the mesh's).
        merge_deg: The facet-merging angle [deg].
        opening: The gripper's largest opening [m].
        upright_tol_deg: A pose is upright when an up axis is within this angle of world +z.
        poses: Its resting poses when they are known already: what :func:`stable_poses` gives
            for the same ``mesh``, ``center_mass`` and ``merge_deg`` (computed otherwise; half
            the time of a graph of a primitive cylinder, 0.5 s for the bottle's scan).
    """
    com = np.asarray(mesh.center_mass if center_mass is None else center_mass, dtype=float)
    poses = list(_stable(mesh, com, merge_deg) if poses is None else poses)
    verts = np.asarray(mesh.convex_hull.vertices)
    pivots: list[Pivot] = []
    arcs = _normal_arcs(poses)
    for (a, b), axis, point, angle, lift in zip(*_edge_lines(poses, verts, com), strict=True):
        rolls = lift > LIFT_TOL
        if rolls and _faces_between(arcs, a, b):
            continue  # it would come to rest on a face on the way
        width = _grasp_width(verts, axis, poses[a].normal_O, point, com)
        graspable = width <= opening - GRASP_MARGIN
        pivots.append(Pivot(a, b, axis, point, float(angle), width, graspable, bool(rolls)))
    up = np.asarray(up_axes_O, dtype=float).reshape(-1, 3)
    cos_up = np.cos(np.radians(upright_tol_deg))
    upright = frozenset(p.index for p in poses if np.any(-up @ p.normal_O >= cos_up))
    return PivotGraph(poses, pivots, upright)


def _grasp_width(
    verts: np.ndarray, axis: np.ndarray, n_rest: np.ndarray, point: np.ndarray, com: np.ndarray
) -> float:
    """The object's width along the pivot axis where it is grasped: at its far end from the
    edge, over the last ``GRASP_SLAB_DEPTH`` (the rule of
    :func:`reorient.geometry.edges.grasp_width`, so a bottle grasped by its cap is narrower than
    its base)."""
    away = _cross(n_rest, axis)  # in the resting face, across the edge
    if away @ (com - point) < 0.0:
        away = -away
    depth = (verts - point) @ away
    far = depth >= depth.max() - GRASP_SLAB_DEPTH
    return float(np.ptp(verts[far] @ axis))


def _faces_between(arcs: np.ndarray, a: int, b: int) -> list[int]:
    """The resting poses other than ``a`` and ``b`` whose normals lie on the arc between theirs
    (within ``ANGLE_TOL_DEG``): the faces an object turning from ``a`` to ``b`` about the line
    where their planes meet would come to rest on first. ``arcs`` (n, n) [rad] holds the angles
    between the poses' normals (:func:`_normal_arcs`)."""
    via = arcs[:, a] + arcs[:, b] - arcs[a, b]
    via[[a, b]] = np.inf
    return [int(k) for k in np.flatnonzero(via < np.radians(ANGLE_TOL_DEG))]


def _normal_arcs(poses: Sequence[StablePose]) -> np.ndarray:
    """The angles between the resting poses' normals, (n, n) [rad]."""
    normals = np.array([p.normal_O for p in poses]).reshape(-1, 3)
    return np.arccos(np.clip(normals @ normals.T, -1.0, 1.0))


#: The fractions of a pivot's turn at which :func:`_edge_lines` tests the object's rise.
_SLERP_T = np.linspace(0.0, 1.0, 19)[1:-1, None]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of 3-vectors, (3,) or row by row (k, 3) (``np.cross`` costs 40 us a call
    on one pair, this a few)."""
    x, y, z = (
        a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
        a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
        a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
    )
    return np.stack([x, y, z], axis=-1)


def _edge_lines(
    poses: Sequence[StablePose], verts: np.ndarray, com: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For every ordered pair of resting poses (a, b) whose normals are not parallel (within
    ``ANGLE_TOL_DEG``), in ``itertools.permutations`` order: the pair (k, 2), the line where
    their planes meet (its unit axis (k, 3) and its point nearest the centre of mass (k, 3)),
    the angle between their normals (k,) [rad], and how far the object rises off the table at
    worst while it turns about that line from resting on a to resting on b (k,) [m]: the largest
    gap between the table, turning about the line, and the object's lowest point. A line just
    outside a rounded or bevelled edge lifts it by a fraction of the edge's radius; a line
    across a face in between (two faces that do not meet) lifts it by much more.

    All pairs at once (a primitive cylinder's 24 poses make 552 pairs: 150 ms one by one); the
    scalars each pair's plan reads are the per-pair arithmetic's, bit for bit (its axis, point and
    angle: the same operations elementwise), and the rises agree with it to about 1e-17 m (the
    batched products' rounding), far below ``LIFT_TOL``.
    """
    n = len(poses)
    pairs = np.array(list(itertools.permutations(range(n), 2)), dtype=int).reshape(-1, 2)
    if len(pairs) == 0:
        return pairs, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0)
    normals = np.array([p.normal_O for p in poses]).reshape(-1, 3)
    offsets = np.array([p.offset for p in poses])
    na, nb = normals[pairs[:, 0]], normals[pairs[:, 1]]
    axis = _cross(na, nb)
    norm = np.array([np.linalg.norm(x) for x in axis])  # as one vector's norm rounds
    meet = norm >= np.sin(np.radians(ANGLE_TOL_DEG))  # parallel planes: no common edge
    pairs, na, nb = pairs[meet], na[meet], nb[meet]
    axis = axis[meet] / norm[meet, None]
    # The edge line: n_a.x = d_a, n_b.x = d_b, at the point nearest the centre of mass.
    rhs = np.stack(
        [offsets[pairs[:, 0]], offsets[pairs[:, 1]], np.array([x @ com for x in axis])], axis=1
    )
    point = np.linalg.solve(np.stack([na, nb, axis], axis=1), rhs[..., None])[..., 0]
    cos = np.array([x @ y for x, y in zip(na, nb, strict=True)])
    angle = np.arccos(np.clip(cos, -1.0, 1.0))
    a3, t = angle[:, None, None], _SLERP_T[None]  # the slerp, every pair and fraction at once
    turned = (np.sin((1 - t) * a3) * na[:, None] + np.sin(t * a3) * nb[:, None]) / np.sin(a3)
    lowest = (verts @ turned.reshape(-1, 3).T).max(axis=0).reshape(len(pairs), -1)
    line = np.array([x @ y for x, y in zip(turned, point, strict=True)]).reshape(len(pairs), -1)
    lift = np.maximum(0.0, (line - lowest).max(axis=1))
    return pairs, axis, point, angle, lift
