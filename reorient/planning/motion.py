"""Collision-aware approach planning: a MuJoCo collision checker, OMPL RRTConnect, timing.

Joint-space paths come from OMPL's RRTConnect (Kuffner and LaValle 2000) with the state validity
given by ``CollisionChecker.is_free`` (``mj_kinematics`` + ``mj_collision`` on a private copy of the
scene's data), then shortcut by OMPL's path simplifier; when the straight joint-space segment from
start to goal is free, it is the path and no tree is grown. Ruckig times them: one rest-to-rest,
straight-line (so the checked segments are the executed ones) segment per waypoint
pair, within the Franka datasheet limits times ``speed_scale``.
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
import ompl.base as ob
import ompl.geometric as og
import ompl.util as ou
import ruckig

from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import ObjectSpec, object_box, object_mesh
from reorient.planning.analytic_ik import flange_fk
from reorient.planning.limits import (  # the datasheet's limits, defined once there
    CARTESIAN_ROTATION_LIMITS,
    CARTESIAN_TRANSLATION_LIMITS,
    PANDA_ACCELERATION_LIMITS,
    PANDA_JERK_LIMITS,
    PANDA_VELOCITY_LIMITS,
)
from reorient.sim.panda import FINGER_OPEN, arm_joint_limits, finger_qpos_adr
from reorient.sim.scene import Scene

#: Fraction of the datasheet limits every joint trajectory is timed at: the safety factor
#: between the planned motion and the limits at which the real robot's controller stops with a
#: limit violation (tracking errors and the gripper's load push the executed motion past the
#: planned one).
SPEED_SCALE = 0.8
Ignore = Collection[int] | None


def _arm_q(q: npt.ArrayLike, name: str) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise ValueError(f"Expected {name} as 7 finite joint positions [rad], got shape {q.shape}")
    return q


def _path(q: npt.ArrayLike, name: str, min_len: int, dt: float) -> np.ndarray:
    Q = np.asarray(q, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 7 or len(Q) < min_len or not np.all(np.isfinite(Q)):
        raise ValueError(f"Expected {name} of shape (n, 7) with n >= {min_len}, got {Q.shape}")
    if dt <= 0:
        raise ValueError(f"dt must be positive, got {dt}")
    return Q


def _scale(speed_scale: float) -> float:
    if not 0.0 < speed_scale <= 1.0:
        raise ValueError(f"speed_scale must be in (0, 1], got {speed_scale}")
    return float(speed_scale)


def _resize(model: mujoco.MjModel, body: int, spec: ObjectSpec, T: np.ndarray) -> None:
    """Give the primitive geom of ``body`` the size of ``spec`` (a cuboid or cylinder whose body
    axes ``T`` relabels as the geom's), in place; a seen hull's body becomes its box
    (:func:`_as_box`); meshes are left as they are."""
    if spec.is_seen_hull:
        if not _as_seen_mesh(model, body, spec):
            _as_box(model, body, spec)
        return
    half_b = 0.5 * spec.extents  # along the spec's axes
    half = np.abs(T[:3, :3]).T @ half_b  # along the body's own axes
    for g in np.flatnonzero(model.geom_bodyid == body):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX and spec.shape == "box":
            model.geom_size[g] = half
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER and spec.shape == "cylinder":
            half = np.array([spec.size[0], spec.size[0], 0.5 * spec.size[1]])
            model.geom_size[g] = [spec.size[0], 0.5 * spec.size[1], 0.0]
        else:
            continue
        model.geom_rbound[g] = float(np.linalg.norm(half))
        model.geom_aabb[g] = [0.0, 0.0, 0.0, *half]


#: How far a held object's seen shape (an object with no model: the hull of what the cameras
#: saw, :mod:`reorient.perception.hull`) may reach into the hand beyond the pads [m]: the shape
#: is the hull of noisy points and their shadow, its surface a few millimetres off the true one
#: (the true objects lie within 4-6 mm of it at the median), and a held hull grazing a finger's
#: side is not the object touching it.
SEEN_SHAPE_TOL = 0.003


def _contact_geoms(model: mujoco.MjModel, body: int) -> np.ndarray:
    """The geoms of ``body`` that take part in collisions."""
    geoms = np.flatnonzero(model.geom_bodyid == body)
    return geoms[(model.geom_contype[geoms] != 0) | (model.geom_conaffinity[geoms] != 0)]


def _as_seen_mesh(model: mujoco.MjModel, body: int, spec: ObjectSpec) -> bool:
    """Make ``body``'s largest collision mesh the seen shape ``spec`` (convex; in its body
    frame, where the checker places the body at the belief's pose) and drop its other geoms
    from collisions, in place; False where the body has no collision mesh with room for its
    vertices (a primitive's: :func:`_as_box` then).

    A compiled model takes no new mesh, but a mesh's vertices can be written over: the seen
    shape's go into the largest part's slots (the rest repeat one of them, which leaves a convex
    shape's support as it is), and the part's hill-climbing graph, built for the old vertices, is
    dropped, so that MuJoCo's convex collision searches every vertex. The planner does not know
    the true shape, and checks against what it saw."""
    geoms = _contact_geoms(model, body)
    meshes = [g for g in geoms if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    if not meshes:
        return False
    g = max(meshes, key=lambda k: int(model.mesh_vertnum[model.geom_dataid[k]]))
    m = int(model.geom_dataid[g])
    verts = np.asarray(object_mesh(spec.kind).vertices, dtype=float)
    room = int(model.mesh_vertnum[m])
    shared = np.count_nonzero(
        (model.geom_type == mujoco.mjtGeom.mjGEOM_MESH) & (model.geom_dataid == m)
    )
    if len(verts) > room or shared > 1:  # too many vertices, or another object's mesh too
        return False
    a = int(model.mesh_vertadr[m])
    model.mesh_vert[a : a + room] = np.vstack([verts, np.repeat(verts[:1], room - len(verts), 0)])
    model.mesh_graphadr[m] = -1
    model.geom_pos[g] = 0.0
    model.geom_quat[g] = [1.0, 0.0, 0.0, 0.0]
    half = 0.5 * (verts.max(0) - verts.min(0))
    model.geom_rbound[g] = float(np.linalg.norm(verts, axis=1).max())
    model.geom_aabb[g] = [*(0.5 * (verts.max(0) + verts.min(0))), *half]
    _only(model, geoms, g)
    return True


def _only(model: mujoco.MjModel, geoms: np.ndarray, g: int) -> None:
    """Leave geom ``g`` the only one of ``geoms`` (one body's) in collisions, in place. The
    body's bounding volume hierarchy was built around its true parts at compile time and the
    seen shape reaches beyond them, so the midphase that reads it is turned off for this
    checker."""
    rest = geoms[geoms != g]
    model.geom_contype[rest] = 0
    model.geom_conaffinity[rest] = 0
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE


def _as_box(model: mujoco.MjModel, body: int, spec: ObjectSpec) -> None:
    """Make ``body``'s first geom the box of the seen hull ``spec`` in the hull's own body frame
    (the body is placed at the belief's pose) and drop its other geoms from collisions, in
    place. The checker's model is compiled with the true object's parts, and a compiled model
    takes no new mesh; the hull's box holds the hull, so the checker is cautious, never blind:
    the planner does not know the true shape it would otherwise check against."""
    geoms = _contact_geoms(model, body)
    g = geoms[0]
    half = 0.5 * np.asarray(spec.extents, dtype=float)  # the hull's mesh is centred on its box
    model.geom_type[g] = mujoco.mjtGeom.mjGEOM_BOX
    model.geom_dataid[g] = -1
    model.geom_size[g] = half
    model.geom_pos[g] = 0.0
    model.geom_quat[g] = [1.0, 0.0, 0.0, 0.0]
    model.geom_rbound[g] = float(np.linalg.norm(half))
    model.geom_aabb[g] = [0.0, 0.0, 0.0, *half]
    _only(model, geoms, g)


class CollisionChecker:
    """Collision queries of the arm against the table, the objects and itself.

    Args:
        scene: The scene.
        data: Data holding the current object poses; copied, never modified.
        ignore_objects: Object indices whose contacts with the robot are allowed (e.g. the
            object being grasped, during the final straight-line move).
        believed: Object poses to check against instead of those in ``data``: index ->
            ``(X_WO, T, spec)``, the pose ``X_WO`` of the object as the planner sees it
            (``spec``, its perceived size) and ``T`` (4, 4) that relabels that body frame as the
            object's own (``X_WO @ T``; identity when they are the same). With depth perception
            the checker's world is the perceived one: each seen object at the pose and, for a
            cuboid or cylinder, the size the robot sees (the checker's own copy of the model with
            those geoms resized; the bottle is its known mesh). Its own shape at the perceived
            pose would not do: a perceived length a few millimetres short sinks the true shape
            into the table when it stands, a radius short puts it into the palm.
    """

    def __init__(
        self,
        scene: Scene,
        data: mujoco.MjData,
        ignore_objects: Collection[int] = (),
        believed: Mapping[int, tuple[np.ndarray, np.ndarray, ObjectSpec]] | None = None,
    ) -> None:
        self.scene, self.model = scene, scene.model
        self.data = copy.copy(data)
        self.ignore_objects = frozenset(ignore_objects)
        self._frames: dict[int, np.ndarray] = {}
        if believed:
            self.model = copy.copy(scene.model)  # resized geoms must not reach the simulation
        #: Per held object, how far the hand may reach into it [m]: 0, or for a seen shape
        #: (an object with no model) ``SEEN_SHAPE_TOL``.
        self._hand_tol: dict[int, float] = {}
        for i, (X, T, spec) in (believed or {}).items():
            T = np.asarray(T, dtype=float)
            self._frames[i] = T
            if spec.is_seen_hull:
                self._hand_tol[i] = SEEN_SHAPE_TOL
            _resize(self.model, scene.body_ids[i], spec, T)
            self._place(i, np.asarray(X, dtype=float) @ T)
        m = self.model
        # The robot is the body tree under link0 (so the slip variant's pad bodies count too).
        robot = np.flatnonzero(m.body_rootid == m.body("link0").id)
        self._robot = np.isin(m.geom_bodyid, robot)
        self._base = m.geom_bodyid == m.body("link0").id
        self._world = m.geom_bodyid == 0
        self._object = np.full(m.ngeom, -1)
        for i, b in enumerate(scene.body_ids):
            self._object[m.geom_bodyid == b] = i
        self._masks: dict[frozenset[int], np.ndarray] = {}
        self._fingers = finger_qpos_adr(m)
        self.lower, self.upper = arm_joint_limits(m)
        # The finger pads: box geoms of the fingers and of the slip variant's pad bodies; they
        # are meant to touch a held object, the palm and the rest of the fingers are not.
        finger_like = [b for b in range(m.nbody) if "finger" in m.body(b).name]
        self._pads = np.isin(m.geom_bodyid, finger_like) & (
            m.geom_type == mujoco.mjtGeom.mjGEOM_BOX
        )
        self._table = np.array([m.geom(g).name == "table" for g in range(m.ngeom)])

    def _place(self, index: int, X_WO: np.ndarray) -> None:
        """Put object ``index`` at ``X_WO`` (its own body frame) in this checker's data."""
        a = self.scene.qpos_adr[index]
        self.data.qpos[a : a + 3] = X_WO[:3, 3]
        mujoco.mju_mat2Quat(
            self.data.qpos[a + 3 : a + 7], np.ascontiguousarray(X_WO[:3, :3]).ravel()
        )

    def _collide(self, q: np.ndarray, gripper_opening: float) -> None:
        self.data.qpos[self.scene.arm_qpos_adr] = q
        self.data.qpos[self._fingers] = gripper_opening
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_collision(self.model, self.data)

    def _pair_mask(self, ignore_objects: Ignore) -> np.ndarray:
        # counts[g1, g2]: whether a contact between geoms g1 and g2 is a collision.
        key = self.ignore_objects if ignore_objects is None else frozenset(ignore_objects)
        if key not in self._masks:
            r, b, w = self._robot, self._base, self._world
            ign = np.isin(self._object, sorted(key)) & (self._object >= 0)
            counts = (r[:, None] | r[None, :]) & ~(ign[:, None] | ign[None, :])
            counts &= ~((b[:, None] & w[None, :]) | (w[:, None] & b[None, :]))
            self._masks[key] = counts
        return self._masks[key]

    def _colliding_pairs(self, ignore_objects: Ignore) -> np.ndarray:
        g = self.data.contact.geom[: self.data.ncon]
        return g[self._pair_mask(ignore_objects)[g[:, 0], g[:, 1]]] if len(g) else g

    def is_free(
        self, q: npt.ArrayLike, gripper_opening: float = FINGER_OPEN, ignore_objects: Ignore = None
    ) -> bool:
        """Whether the robot at ``q`` touches nothing (the base on the table excepted).

        Args:
            q: Arm configuration, shape (7,) [rad].
            gripper_opening: Opening of each finger [m], 0 (closed) to ``FINGER_OPEN`` (open).
            ignore_objects: Object indices to ignore; None uses the checker's own set.
        """
        self._collide(_arm_q(q, "q"), gripper_opening)
        return len(self._colliding_pairs(ignore_objects)) == 0

    def _label(self, g: int) -> str:
        m = self.model
        name = m.geom(g).name or f"geom {g}"
        return f"{m.body(m.geom_bodyid[g]).name}/{name}"

    def contacts(
        self, q: npt.ArrayLike, gripper_opening: float = FINGER_OPEN, ignore_objects: Ignore = None
    ) -> list[tuple[str, str]]:
        """The colliding pairs at ``q`` as ``("body/geom", "body/geom")`` labels, for debugging."""
        self._collide(_arm_q(q, "q"), gripper_opening)
        return [(self._label(a), self._label(b)) for a, b in self._colliding_pairs(ignore_objects)]

    def object_boxes(self, exclude: int) -> list[OrientedBox]:
        """The planning boxes of every object but ``exclude`` where this checker holds them
        (their perceived poses, with perception)."""
        out = []
        for i, spec in enumerate(self.scene.objects):
            if i == exclude:
                continue
            a = self.scene.qpos_adr[i]
            X = np.eye(4)
            X[:3, 3] = self.data.qpos[a : a + 3]
            mat = np.empty(9)
            mujoco.mju_quat2Mat(mat, self.data.qpos[a + 3 : a + 7])
            X[:3, :3] = mat.reshape(3, 3)
            if i in self._frames:  # the checker's body frame back to the object's own
                X = X @ np.linalg.inv(self._frames[i])
            out.append(object_box(spec, X))
        return out

    def objects_hit(
        self, q: npt.ArrayLike, gripper_opening: float = FINGER_OPEN, ignore_objects: Ignore = None
    ) -> frozenset[int]:
        """The objects (scene indices) the robot at ``q`` collides with."""
        self._collide(_arm_q(q, "q"), gripper_opening)
        hit = self._object[self._colliding_pairs(ignore_objects).ravel()]
        return frozenset(int(i) for i in hit[hit >= 0])

    def held_object_contacts(
        self,
        q: npt.ArrayLike,
        gripper_opening: float,
        index: int,
        X_WO: npt.ArrayLike,
        table_tol: float = 0.002,
        object_tol: float = 0.001,
    ) -> list[tuple[str, str]]:
        """Contacts that a held object at ``X_WO`` must not make with the robot at ``q``.

        The object ``index`` is moved to ``X_WO`` in this checker's private data (and put back
        afterwards), then collided: it may touch the finger pads, and the table or another
        object by less than ``table_tol`` or ``object_tol`` of penetration [m] (it stands on the
        table, on its pivot edge); any contact with the palm or the rest of the fingers, or a
        deeper one with the table or another object, is returned as ``("body/geom",
        "body/geom")`` labels. The robot's own collisions are :meth:`is_free`'s.

        Args:
            q: Arm configuration, shape (7,) [rad].
            gripper_opening: Opening of each finger [m].
            index: The held object.
            X_WO: Its pose, shape (4, 4).
            table_tol: Allowed penetration into the table [m].
            object_tol: Allowed penetration into another object [m].
        """
        g1, g2 = self._held_bad(q, gripper_opening, index, X_WO, table_tol, object_tol)
        return [(self._label(a), self._label(b)) for a, b in zip(g1, g2, strict=True)]

    def held_object_hits(
        self, q: npt.ArrayLike, gripper_opening: float, index: int, X_WO: npt.ArrayLike
    ) -> frozenset[int]:
        """The other objects (scene indices) that the held object at ``X_WO`` collides with
        (:meth:`held_object_contacts`)."""
        _, g2 = self._held_bad(q, gripper_opening, index, X_WO, 0.002, 0.001)
        hit = self._object[g2]
        return frozenset(int(i) for i in hit[hit >= 0])

    def _held_bad(
        self,
        q: npt.ArrayLike,
        gripper_opening: float,
        index: int,
        X_WO: npt.ArrayLike,
        table_tol: float,
        object_tol: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The geom pairs of :meth:`held_object_contacts`: the held object's, and what it hits."""
        X = np.asarray(X_WO, dtype=float)
        if index in self._frames:
            X = X @ self._frames[index]
        d = self.data
        a = self.scene.qpos_adr[index]
        saved = d.qpos[a : a + 7].copy()
        self._place(index, X)
        try:
            self._collide(_arm_q(q, "q"), gripper_opening)
            g = d.contact.geom[: d.ncon]
            dist = d.contact.dist[: d.ncon]
            swap = self._object[g[:, 0]] != index  # the held object's geom first
            g1 = np.where(swap, g[:, 1], g[:, 0])
            g2 = np.where(swap, g[:, 0], g[:, 1])
            mine = (self._object[g1] == index) & (self._object[g2] != index)
            # Any contact of a known object with the hand counts; a seen shape's deeper than
            # its tolerance.
            hand = dist < -self._hand_tol[index] if index in self._hand_tol else True
            bad = mine & (
                (self._robot[g2] & ~self._pads[g2] & hand)
                | (self._table[g2] & (dist < -table_tol))
                | (~self._robot[g2] & (self._object[g2] >= 0) & (dist < -object_tol))
            )  # the floor, far below, never
            return g1[bad], g2[bad]
        finally:
            d.qpos[a : a + 7] = saved

    def min_distance_to(
        self, q: npt.ArrayLike, geom_ids: Collection[int], gripper_opening: float = FINGER_OPEN
    ) -> float:
        """Smallest signed distance from a robot collision geom to any of ``geom_ids`` [m],
        capped at 0.2 m."""
        self._collide(_arm_q(q, "q"), gripper_opening)
        m, d = self.model, self.data
        mine = np.flatnonzero(self._robot & ((m.geom_contype | m.geom_conaffinity) > 0))
        dist = [mujoco.mj_geomDistance(m, d, a, b, 0.2, None) for a in mine for b in geom_ids]
        return float(min(dist, default=0.2))


def _shortcut(simplifier: og.PathSimplifier, path: og.PathGeometric) -> None:
    """Remove waypoints, then pull the path taut; every change passes ``checkMotion``.

    The first steps of OMPL's ``PathSimplifier::simplify`` (reduce, collapse, reduce up to five
    more times), then one rope shortcut instead of its shortcut rounds and B-spline smoothing.
    Deterministic given OMPL's seed.
    """
    more = simplifier.reduceVertices(path)
    simplifier.collapseCloseVertices(path)
    for _ in range(5):
        if not more:
            break
        more = simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path)


def plan_rrtconnect(
    checker: CollisionChecker,
    q_start: npt.ArrayLike,
    q_goal: npt.ArrayLike,
    timeout: float = 2.0,
    seed: int = 0,
    simplify: bool = True,
    max_step: float = 0.01,
    gripper_opening: float = FINGER_OPEN,
    direct: bool = True,
) -> np.ndarray | None:
    """Plan a collision-free joint-space path with OMPL's RRTConnect.

    The path is checked at the same resolution however it is found: every motion between two
    waypoints passes OMPL's ``checkMotion`` (states ``max_step`` apart along it). With ``direct``,
    the straight segment from start to goal is tried first and returned when free (the shortest
    joint-space path, and what shortcutting converges to when nothing is in the way). Otherwise
    RRTConnect searches, and the simplifier removes waypoints (``reduceVertices``,
    ``collapseCloseVertices``) and pulls the path taut (``ropeShortcutPath``), with far fewer
    collision checks than OMPL's ``simplifyMax`` (which adds B-spline smoothing and repeated
    shortcut rounds): ruckig stops at every waypoint anyway, so smoothing the corners of a path
    buys nothing here (see docs/history.md, Approach path shortcuts).

    Args:
        checker: The collision checker (its ``ignore_objects`` apply).
        q_start: Start configuration, shape (7,) [rad].
        q_goal: Goal configuration, shape (7,) [rad].
        timeout: Planning time limit [s].
        seed: Seed of OMPL's random number generator (reproducible paths).
        simplify: Shortcut the path with OMPL's simplifier.
        max_step: Largest joint-space step between collision checks along a motion [rad]
            (0.01 rad moves the hand about 1 cm at full reach).
        gripper_opening: Opening of each finger during the motion [m].
        direct: Return the straight segment from start to goal when it is free.

    Returns:
        The waypoints from ``q_start`` to ``q_goal``, shape (k, 7) [rad], or None if no path was
        found in time.

    Raises:
        ValueError: If the start or goal is malformed, outside the joint limits or in collision.
    """
    ends = {"q_start": _arm_q(q_start, "q_start"), "q_goal": _arm_q(q_goal, "q_goal")}
    for name, q in ends.items():
        if np.any(q < checker.lower) or np.any(q > checker.upper):
            raise ValueError(f"{name} is outside the joint limits: {np.round(q, 3)}")
        if not checker.is_free(q, gripper_opening):
            raise ValueError(f"{name} is in collision: {checker.contacts(q, gripper_opening)}")
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LogLevel.LOG_NONE)  # setSeed logs an error after the first plan (harmless)
    try:
        ou.RNG.setSeed(int(seed) % (2**31 - 1) + 1)  # OMPL ignores seed 0
        setup, si, start, goal, _valid = _ompl_problem(
            checker, ends["q_start"], ends["q_goal"], max_step, gripper_opening
        )
        if direct:
            setup.setup()  # checkMotion needs the space information set up
            if si.checkMotion(start, goal):
                return np.array([ends["q_start"], ends["q_goal"]])
        setup.solve(float(timeout))
        if not setup.haveExactSolutionPath():
            return None
        path = setup.getSolutionPath()
        if simplify:
            _shortcut(og.PathSimplifier(si), path)
        return np.array(
            [[path.getState(k)[i] for i in range(7)] for k in range(path.getStateCount())]
        )
    finally:
        ou.setLogLevel(level)


def _ompl_problem(
    checker: CollisionChecker,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    max_step: float,
    gripper_opening: float,
) -> tuple[Any, Any, Any, Any, Any]:
    """The RRTConnect problem of :func:`plan_rrtconnect`: the joint space within the limits,
    the checker as the validity test (motions checked every ``max_step``), the start and goal;
    returns the setup, its space information, the two states and the validity test (which the
    caller keeps alive while OMPL calls it)."""
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    bounds.low, bounds.high = checker.lower.tolist(), checker.upper.tolist()
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)

    def is_valid(state: ob.State) -> bool:  # unvalidated fast path of checker.is_free
        checker._collide(np.array([state[i] for i in range(7)]), gripper_opening)
        return len(checker._colliding_pairs(None)) == 0

    setup.setStateValidityChecker(is_valid)
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(max_step / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i in range(7):  # (space.copyFromReals segfaults before the space's setup())
        start[i], goal[i] = float(q_start[i]), float(q_goal[i])
    setup.setStartAndGoalStates(start, goal)
    setup.setPlanner(og.RRTConnect(si))
    return setup, si, start, goal, is_valid


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Arm joint trajectory sampled at a fixed timestep.

    Attributes:
        t: Sample times, shape (N,) [s], uniform from 0.
        q: Joint positions, shape (N, 7) [rad].
        qd: Joint velocities, shape (N, 7) [rad/s].
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.t)
        if n == 0 or self.q.shape != (n, 7) or self.qd.shape != (n, 7):
            raise ValueError(f"Expected t (N,), q and qd (N, 7), got {self.q.shape}")

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return float(self.t[-1] - self.t[0])

    def concatenate(self, other: JointTrajectory, atol: float = 1e-6) -> JointTrajectory:
        """This trajectory followed by ``other``, which must start where this one ends [rad]."""
        if not np.allclose(other.q[0], self.q[-1], atol=atol):
            raise ValueError("other trajectory does not start where this one ends")
        t = np.concatenate([self.t, self.t[-1] + other.t[1:] - other.t[0]])
        return JointTrajectory(
            t, np.vstack([self.q, other.q[1:]]), np.vstack([self.qd, other.qd[1:]])
        )


#: Points along a segment at which the flange's motion per unit of the path parameter is
#: measured (the Cartesian bounds of :func:`_segment`).
CARTESIAN_SAMPLES = 17


def _flange_rates(q0: np.ndarray, q1: np.ndarray) -> tuple[float, float]:
    """The flange's largest translation [m] and rotation [rad] per unit of ``s`` along the
    straight joint segment ``q0 + s (q1 - q0)``, from its forward kinematics at
    ``CARTESIAN_SAMPLES`` points (finite differences)."""
    s = np.linspace(0.0, 1.0, CARTESIAN_SAMPLES)
    X = flange_fk(q0 + s[:, None] * (q1 - q0))
    ds = s[1] - s[0]
    dp = np.linalg.norm(np.diff(X[:, :3, 3], axis=0), axis=1) / ds
    R = np.einsum("nji,njk->nik", X[:-1, :3, :3], X[1:, :3, :3])
    dtheta = np.arccos(np.clip(0.5 * (np.trace(R, axis1=1, axis2=2) - 1.0), -1.0, 1.0)) / ds
    return float(dp.max()), float(dtheta.max())


def _segment(q0: np.ndarray, q1: np.ndarray, dt: float, scale: float) -> JointTrajectory:
    # Ruckig on s in [0, 1], q = q0 + s (q1 - q0), with the tightest limits mapped onto s:
    # exactly straight (ruckig's Phase synchronisation falls back to Time, off the line, when
    # another joint's scaled limit binds). The joints' limits, and the flange's: its translation
    # and rotation per unit of s bound s's velocity, acceleration and jerk (the terms of the
    # path's curvature left out, which the margin of ``scale`` covers; see docs/history.md).
    d = np.abs(q1 - q0)
    d = np.where(d > 0, d, np.nan)  # a joint that does not move sets no bound (nanmin skips it)
    dp, dtheta = _flange_rates(q0, q1)
    cart = [
        min(lim_p / max(dp, 1e-12), lim_r / max(dtheta, 1e-12))
        for lim_p, lim_r in zip(
            CARTESIAN_TRANSLATION_LIMITS, CARTESIAN_ROTATION_LIMITS, strict=True
        )
    ]
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [1.0]  # velocities default to 0
    inp.max_velocity = [scale * float(min(np.nanmin(PANDA_VELOCITY_LIMITS / d), cart[0]))]
    inp.max_acceleration = [scale * float(min(np.nanmin(PANDA_ACCELERATION_LIMITS / d), cart[1]))]
    inp.max_jerk = [scale * float(min(np.nanmin(PANDA_JERK_LIMITS / d), cart[2]))]
    traj = ruckig.Trajectory(1)
    result = ruckig.Ruckig(1).calculate(inp, traj)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"ruckig failed with {result}")
    T = traj.duration
    t = dt * np.arange(int(np.ceil(T / dt - 1e-9)) + 1)
    s, sd = np.array([traj.at_time(min(tk, T))[:2] for tk in t]).reshape(len(t), 2).T
    s[-1], sd[-1] = 1.0, 0.0
    return JointTrajectory(t, q0 + s[:, None] * (q1 - q0), sd[:, None] * (q1 - q0))


def time_parameterize(
    waypoints: npt.ArrayLike, dt: float = 0.002, speed_scale: float = SPEED_SCALE
) -> JointTrajectory:
    """Time a waypoint path with ruckig, stopping at each waypoint.

    Args:
        waypoints: Joint-space waypoints, shape (k, 7) [rad], k >= 1.
        dt: Sample timestep [s] (the simulation timestep).
        speed_scale: Fraction of the datasheet velocity, acceleration and jerk limits, in (0, 1],
            of the joints and of the flange's translation and rotation.

    Returns:
        A trajectory at rest at both ends, through every waypoint along straight segments.
    """
    W = _path(waypoints, "waypoints", 1, dt)
    scale = _scale(speed_scale)
    traj = JointTrajectory(np.zeros(1), W[:1].copy(), np.zeros((1, 7)))
    for q0, q1 in itertools.pairwise(W):
        if np.max(np.abs(q1 - q0)) > 1e-12:
            traj = traj.concatenate(_segment(q0, q1, dt, scale))
    return traj
