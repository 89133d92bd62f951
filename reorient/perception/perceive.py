"""What the robot believes about the objects: the closed loop's eyes.

A :class:`Perceiver` looks with some of the scene's cameras, fused into one cloud (the rollout
uses the fixed ``overhead`` camera alone; the ``wrist`` camera on the hand can be added), and
turns each object's points into a :class:`Belief`: an
:class:`~reorient.geometry.objects.ObjectSpec` and a pose ``X_WO`` that the unchanged planning
pipeline takes in place of the simulator's. The rollout looks before planning each object (and
before choosing the handling order) and again after each pivot, where the robot's own success
check is made on what it sees (:func:`perceived_success`); the final judgement stays on the true
state.

From points to a belief, by the estimator its kind's registry entry names
(:attr:`reorient.geometry.objects.ObjectKind.estimator`; the object's kind is known, as in a list
of the objects on the table; its size and pose are not):

- ``top_face_box`` (the cuboid): the gravity-aligned box
  (:func:`reorient.perception.fit.gravity_aligned_box`), its rectangle refitted to the top face
  alone (:func:`_top_face_box`), is the object, its longest side the up axis (the rule of
  :func:`reorient.geometry.objects.upright_axes`);
- ``lying_circle`` (the cylinder): the box's longest side is its axis (the sampler's cylinders
  are longer than wide: 90-220 mm against 30-70 mm); lying, its radius and position across come
  from a circle fitted to the cross-section (:func:`_lying_circle`);
- ``mesh_registration`` (the bottle and every other scan): the mesh registered to the points on
  one of its resting poses, against the side the camera can see
  (:func:`reorient.perception.register.register_mesh`);
- an object with no model (``unknown:<kind>``, the Perceiver's ``unknown``): no estimator, since
  there is no kind to know; its points and their shadow make a hull, carved by a second look
  from above, and the hull is the object believed in (:mod:`reorient.perception.hull`).

The robot's own body is removed from each image before anything else, as a self-filter with the
robot's known model and joint angles does on a real robot: here from the renderer's labels of the
robot's geoms (exact), never of the objects'. What the arm hides stays hidden.

Which belief is which object's is bookkeeping (the row it goes to): the nearest true box centre
within ``MATCH_DISTANCE`` (:func:`reorient.perception.estimate.match_estimates`); an object with no
estimate there is not seen, a ``perception`` failure.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Collection, Sequence
from dataclasses import asdict, dataclass

import mujoco
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import QhullError

from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import (
    PERCEIVED_KINDS,
    ObjectSpec,
    object_box,
    object_kind,
    upright_axes,
)
from reorient.perception.depth import DepthNoise, backproject, intrinsics, render_depth
from reorient.perception.estimate import (
    SEGMENTERS,
    ObjectEstimate,
    estimate_errors,
    fit_segments,
    match_estimates,
)
from reorient.perception.fit import EstimatedBox, gravity_aligned_box
from reorient.perception.hull import carved_hull, seen_object
from reorient.perception.register import register_mesh
from reorient.perception.segment import cluster_points, remove_table, render_labels
from reorient.sim.cameras import CAMERA_RESOLUTION, camera_pose
from reorient.sim.scene import Scene

#: Where the planner's object poses come from: the simulator (``truth``) or the depth cameras.
PERCEPTION_SOURCES = ("truth", "depth")
#: The cameras a look fuses.
LOOK_CAMERAS = ("overhead", "wrist")
#: The wrist camera's points of an object are taken within this of its prior box [m].
SECOND_LOOK_CROP = 0.015
#: Fewest points of the object in the wrist camera's image for a second look to count.
SECOND_LOOK_MIN_POINTS = 100
#: The same for the fused cloud of a second look: the wrist camera, above the object's middle,
#: sees both edges of a side alike.
SECOND_LOOK_EDGE_PIXELS = 0.0
#: Pixels added to each side of a box's rectangle, in total (half at each end): the edge facing
#: away from the camera is seen at the last pixel centre on the object, on average half a pixel
#: inside; the edge facing it is seen exactly (the side below it projects onto it). Measured on 8
#: random cuboids and cylinders each (seed 9, 1 mm noise): mean side errors +0.4 / 0.0 / -3.8 mm
#: (cuboid) with none, +1.6 / +2.0 / -0.5 with a whole pixel, +1.0 / +1.0 / -2.2 with half.
EDGE_PIXELS = 0.5


@dataclass(frozen=True)
class PerceptionConfig:
    """How the robot sees the objects (``--perception``, ``--segmentation``, ``--depth-noise``).

    Attributes:
        source: ``truth`` (the simulator's poses, the default) or ``depth`` (the cameras).
        segmentation: ``geometric`` (points above the table clustered, no simulator labels) or
            ``render`` (the renderer's object labels: privileged, for ablations).
        depth_noise_mm: Standard deviation of the depth noise at 1 m [mm]
            (:class:`reorient.perception.depth.DepthNoise`; it grows with depth squared).
    """

    source: str = "truth"
    segmentation: str = "geometric"
    depth_noise_mm: float = 1.0

    def __post_init__(self) -> None:
        if self.source not in PERCEPTION_SOURCES:
            raise ValueError(
                f"Unknown perception {self.source!r}; valid: {', '.join(PERCEPTION_SOURCES)}"
            )
        if self.segmentation not in SEGMENTERS:
            raise ValueError(
                f"Unknown segmentation {self.segmentation!r}; valid: {', '.join(SEGMENTERS)}"
            )
        if not np.isfinite(self.depth_noise_mm) or self.depth_noise_mm < 0:
            raise ValueError(f"depth noise must be >= 0 mm, got {self.depth_noise_mm}")

    @property
    def uses_cameras(self) -> bool:
        """Whether the planner reads the cameras (``source == "depth"``)."""
        return self.source == "depth"

    def check_kinds(self, kinds: Sequence[str]) -> None:
        """Refuse object ``kinds`` that this source cannot estimate (with the cameras: those not
        in :data:`PERCEIVED_KINDS`), naming them and the valid ones.

        Raises:
            ValueError: If a kind cannot be perceived.
        """
        unseen = [k for k in kinds if object_kind(k).estimator is None]
        if self.uses_cameras and unseen:
            raise ValueError(
                f"depth perception has no estimator for {unseen}; valid kinds: {PERCEIVED_KINDS}"
            )

    @property
    def noise(self) -> DepthNoise:
        """The sensor noise model."""
        return DepthNoise(sigma_1m=1e-3 * self.depth_noise_mm)

    def to_json(self) -> dict[str, object]:
        """The settings as stored in ``run.json`` (``perception``)."""
        return asdict(self)


@dataclass(frozen=True)
class Belief:
    """What the robot believes about one object.

    Attributes:
        spec: The object as perceived (a cuboid's or cylinder's size from its box; the bottle's
            known model).
        X_WO: Its perceived pose, in the body frame of ``spec``, (4, 4).
        estimate: The segment and its box.
        looks: The looks its points come from: 1 (the overhead camera), 2 (and a second look
            with the wrist camera, :meth:`Perceiver.second_look`).
    """

    spec: ObjectSpec
    X_WO: np.ndarray
    estimate: ObjectEstimate
    looks: int = 1


@dataclass(frozen=True)
class Look:
    """One look: each camera's noisy depth image [m] (0: no return) and the estimates."""

    depth: dict[str, np.ndarray]
    estimates: list[ObjectEstimate]


class Perceiver:
    """The cameras of one scene and the estimates made from them (see the module docstring).

    Args:
        scene: The scene; its model has the cameras (:mod:`reorient.sim.cameras`).
        config: Segmenter and noise.
        rng: Draws the depth noise (and the registration's point subsets).
        cameras: The cameras fused in a look.
        unknown: The objects (indices) whose kind the robot is not told: each is believed to be
            the hull of what the cameras see of it (:func:`seen_belief`).
    """

    def __init__(
        self,
        scene: Scene,
        config: PerceptionConfig,
        rng: np.random.Generator,
        cameras: Sequence[str] = LOOK_CAMERAS,
        unknown: Collection[int] = (),
    ) -> None:
        self.scene, self.config, self.rng = scene, config, rng
        self.cameras = tuple(cameras)
        self.unknown = frozenset(unknown)
        model = scene.model
        self.renderers = {
            cam: mujoco.Renderer(
                model, height=CAMERA_RESOLUTION[cam][1], width=CAMERA_RESOLUTION[cam][0]
            )
            for cam in self.cameras
        }
        link0 = model.body("link0").id
        self.robot_bodies = tuple(
            b for b in range(model.nbody) if model.body_rootid[b] == model.body_rootid[link0]
        )
        self.last: Look | None = None
        #: Seconds spent simulating the cameras so far (rendering, the sensor's noise, the
        #: self-filter): what a real camera's driver would hand over, apart from perception.
        self.camera_seconds = 0.0

    def close(self) -> None:
        """Free the renderers."""
        for r in self.renderers.values():
            r.close()

    def look(self, data: mujoco.MjData) -> Look:
        """Render every camera, drop the robot's pixels, add the sensor's noise, back-project,
        fuse, and segment and fit (the configured segmenter). Only the look cameras: the wrist
        camera a second look adds is not one of them, wherever the arm has left it."""
        clouds, object_labels, depths = [], [], {}
        for cam in self.cameras:
            noisy, seg, K, X_WC = self._render(data, cam)
            depths[cam] = noisy
            valid = noisy > 0.0
            clouds.append(backproject(noisy, K, X_WC))
            if self.config.segmentation == "render":
                object_labels.append(seg[valid])
        points = np.concatenate(clouds)
        labels = np.concatenate(object_labels) if object_labels else None
        estimates = fit_segments(
            points, self.scene.table_z, labels, len(self.scene.objects), self._pixel(data)
        )
        self.last = Look(depths, estimates)
        return self.last

    def _render(
        self, data: mujoco.MjData, cam: str
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Camera ``cam``'s noisy depth image with the robot's pixels removed (0: no return),
        its segmentation image (indices below the object count are the objects, the rest the
        robot), its intrinsics and its pose ``X_WC``."""
        t0 = time.perf_counter()
        renderer = self.renderers[cam]
        depth = render_depth(renderer, data, cam)
        K = intrinsics(self.scene.model, cam, renderer.width, renderer.height)
        noisy = self.config.noise.apply(depth, K, self.rng)
        seg = render_labels(renderer, data, cam, (*self.scene.body_ids, *self.robot_bodies))
        noisy[seg >= len(self.scene.objects)] = 0.0  # the self-filter
        self.camera_seconds += time.perf_counter() - t0
        return noisy, seg, K, camera_pose(self.scene.model, data, cam)

    def _pixel(self, data: mujoco.MjData) -> float:
        """The edge correction of the box fit [m]: ``EDGE_PIXELS`` of the first camera's pixel on
        the table (a pixel is 3.2 mm for the overhead camera 1.40 m above it)."""
        cam = self.cameras[0]
        K = intrinsics(self.scene.model, cam, *CAMERA_RESOLUTION[cam])
        height = float(camera_pose(self.scene.model, data, cam)[2, 3] - self.scene.table_z)
        return EDGE_PIXELS * height / K[1, 1]

    def beliefs(self, data: mujoco.MjData) -> list[Belief | None]:
        """Look, and per object of the scene its belief, or None where it is not seen."""
        look = self.look(data)
        matched = match_estimates(self.scene, data, look.estimates)
        # The bottle's position is refined against the mesh as seen from the first camera.
        eye = camera_pose(self.scene.model, data, self.cameras[0])[:3, 3]
        pixel = self._pixel(data)
        out: list[Belief | None] = []
        for k, (obj, est) in enumerate(zip(self.scene.objects, matched, strict=True)):
            if est is None:
                out.append(None)
            elif k in self.unknown:
                out.append(seen_belief(est, [(est.points, eye)], self.scene.table_z))
            else:
                out.append(belief(obj.kind, est, self.scene.table_z, self.rng, eye, pixel))
        return out

    def second_look(self, data: mujoco.MjData, prior: Belief) -> Belief | None:
        """A second look at one object with the wrist camera, from where the arm is: its points
        there (the robot's pixels removed, the table removed, the cluster nearest the prior's
        box within ``SECOND_LOOK_CROP`` of it) fused with the prior's own points, and the belief
        made again from both, each camera's model side seen from its own eye (the wrist image is
        kept as ``last``); None if the wrist camera sees too little of it
        (``SECOND_LOOK_MIN_POINTS``)."""
        cam = "wrist"
        if cam not in self.renderers:
            w, h = CAMERA_RESOLUTION[cam]
            self.renderers[cam] = mujoco.Renderer(self.scene.model, height=h, width=w)
        noisy, _, K, X_WC = self._render(data, cam)
        points = remove_table(backproject(noisy, K, X_WC), self.scene.table_z)
        near = _near_box(points, prior.estimate.box, SECOND_LOOK_CROP)
        clusters = cluster_points(near) if len(near) else []
        if not clusters:
            return None
        centre = prior.estimate.box.center[:2]
        mine = min(clusters, key=lambda c: float(np.linalg.norm(c[:, :2].mean(0) - centre)))
        if len(mine) < SECOND_LOOK_MIN_POINTS:
            return None
        fused = np.concatenate([prior.estimate.points, mine])
        pixel = SECOND_LOOK_EDGE_PIXELS * float(X_WC[2, 3] - self.scene.table_z) / K[1, 1]
        try:
            box = gravity_aligned_box(fused, self.scene.table_z, pixel=pixel)
        except ValueError:
            return None
        est = ObjectEstimate(box, fused, prior.estimate.label)
        overhead = camera_pose(self.scene.model, data, self.cameras[0])[:3, 3]
        self.last = Look({cam: noisy}, [est])
        if prior.spec.is_seen_hull:  # each camera's hull holds it: their intersection
            views = [(prior.estimate.points, overhead), (mine, X_WC[:3, 3])]
            b = seen_belief(est, views, self.scene.table_z)
        else:
            eyes = np.stack([overhead, X_WC[:3, 3]])
            b = belief(prior.spec.kind, est, self.scene.table_z, self.rng, eyes, pixel)
        return None if b is None else dataclasses.replace(b, looks=prior.looks + 1)


def _near_box(points: np.ndarray, box: EstimatedBox, margin: float) -> np.ndarray:
    """The points whose position in the table plane lies within ``margin`` of ``box``'s
    rectangle [m]."""
    local = (points[:, :2] - box.center[:2]) @ box.X_WB[:2, :2]
    half = 0.5 * box.extents[:2] + margin
    return points[np.all(np.abs(local) <= half, axis=1)]


def seen_belief(
    est: ObjectEstimate, views: Sequence[tuple[np.ndarray, np.ndarray]], table_z: float
) -> Belief | None:
    """The belief in an object with no model: the hull carved from ``views`` (each its points
    of the object and its camera's position) inside its estimate's box
    (:func:`reorient.perception.hull.carved_hull`), made an object of its own kind
    (:func:`reorient.perception.hull.seen_object`), or None where the points span no hull (too
    few, or the views disagree)."""
    try:
        try:
            shape = carved_hull(views, table_z, est.box)
        except QhullError:  # nearly coplanar facets: the points again at 0.1 mm, far below noise
            shape = carved_hull([(np.round(p, 4), e) for p, e in views], table_z, est.box)
        spec, X_WO = seen_object(est.box, shape)
    except (ValueError, QhullError):
        return None
    return Belief(spec, X_WO, est)


def belief(
    kind: str,
    est: ObjectEstimate,
    table_z: float,
    rng: np.random.Generator | None = None,
    camera: np.ndarray | None = None,
    pixel: float = 0.0,
) -> Belief:
    """The spec and pose of an object of ``kind`` from its estimate, by its kind's estimator
    (:attr:`reorient.geometry.objects.ObjectKind.estimator`; see the module docstring);
    ``pixel`` is the width of a pixel on the table [m] (the box fit's edge correction).

    Raises:
        ValueError: For a kind that depth perception has no estimator for (the valid ones are
            listed).
    """
    name = object_kind(kind).estimator
    if name is None:
        raise ValueError(f"no perception for object kind {kind!r}; valid: {PERCEIVED_KINDS}")
    return _ESTIMATORS[name](kind, est, table_z, rng, camera, pixel)


def _box_frame(box: EstimatedBox) -> tuple[np.ndarray, int, int, int]:
    """A pose whose body z is the box's longest side (the up axis of a lying primitive), and the
    box's axes ``a, b, up`` in that (right-handed, cyclic) order."""
    axes = box.X_WB[:3, :3]  # columns: the longer side, the shorter side, vertical
    up = int(np.argmax(box.extents))
    a, b = (up + 1) % 3, (up + 2) % 3
    X = np.eye(4)
    X[:3, :3] = axes[:, [a, b, up]]
    X[:3, 3] = box.center
    return X, a, b, up


def _top_face_belief(
    kind: str,
    est: ObjectEstimate,
    table_z: float,
    rng: np.random.Generator | None = None,
    camera: np.ndarray | None = None,
    pixel: float = 0.0,
) -> Belief:
    """A box from its top face (:func:`_top_face_box`)."""
    box = _top_face_box(est.points, est.box, table_z, pixel)
    X, a, b, up = _box_frame(box)
    ext = box.extents
    return Belief(ObjectSpec(kind, (ext[a], ext[b], ext[up])), X, est)


def _lying_circle_belief(
    kind: str,
    est: ObjectEstimate,
    table_z: float,
    rng: np.random.Generator | None = None,
    camera: np.ndarray | None = None,
    pixel: float = 0.0,
) -> Belief:
    """A cylinder from its box; lying, its cross-section from a circle fitted to the points."""
    box = est.box
    X, a, b, up = _box_frame(box)
    axes, ext = box.X_WB[:3, :3], box.extents
    spec = ObjectSpec(kind, (0.25 * (ext[a] + ext[b]), ext[up]))
    if up != 2:  # lying: its cross-section from a circle fitted to the points
        across = axes[:, a] if a != 2 else axes[:, b]
        shift, radius = _lying_circle(est.points, box.center, across, table_z, spec.size[0])
        spec = ObjectSpec(kind, (radius, ext[up]))
        X[:3, 3] = box.center + shift * across
        X[2, 3] = table_z + radius
    return Belief(spec, X, est)


def _mesh_belief(
    kind: str,
    est: ObjectEstimate,
    table_z: float,
    rng: np.random.Generator | None = None,
    camera: np.ndarray | None = None,
    pixel: float = 0.0,
) -> Belief:
    """A scan's mesh registered to the points on one of its resting poses
    (:func:`reorient.perception.register.register_mesh`), seen from ``camera``.

    Raises:
        ValueError: Without the camera's position (the registration matches the model's side
            that faces it).
    """
    if camera is None:
        raise ValueError(f"registering a {kind} needs the camera's position")
    spec = ObjectSpec.scan(kind)
    return Belief(spec, register_mesh(est.points, spec, est.box, table_z, camera, rng).X_WO, est)


#: The estimators by name (:data:`reorient.geometry.objects.ESTIMATORS`).
_ESTIMATORS = {
    "top_face_box": _top_face_belief,
    "lying_circle": _lying_circle_belief,
    "mesh_registration": _mesh_belief,
}


#: Smallest half-width of a cuboid's top-face band [m].
TOP_BAND_MIN = 0.003


def _top_face_box(
    points: np.ndarray, box: EstimatedBox, table_z: float, pixel: float
) -> EstimatedBox:
    """A cuboid's box with its rectangle fitted to its top face alone, the height kept.

    The sides seen obliquely spread toward the camera with the depth noise (each point moves
    along its ray) and pulled the whole box's centre 3 mm toward it; the top face, seen nearly
    head-on, has the footprint's exact outline. Its points: within three robust standard
    deviations (at least ``TOP_BAND_MIN``) of the top's height.
    """
    top = table_z + box.extents[2]
    near = points[np.abs(points[:, 2] - top) < 0.01, 2]
    sigma = 1.4826 * float(np.median(np.abs(near - np.median(near)))) if len(near) else 0.0
    face = points[points[:, 2] >= top - max(TOP_BAND_MIN, 3.0 * sigma)]
    if len(face) < 30:
        return box
    try:
        flat = gravity_aligned_box(face, table_z, pixel=pixel)
    except ValueError:
        return box
    center = np.array([*flat.center[:2], box.center[2]])
    return EstimatedBox(center, flat.yaw, np.array([*flat.extents[:2], box.extents[2]]), box.points)


#: The lying cylinder's circle fit stays within this fraction of the box's radius of it, in radius
#: and in centre (the box's error is 1-3 mm on radii of 20-40 mm: well inside).
CIRCLE_BOUND = 0.3


def _lying_circle(
    points: np.ndarray, center: np.ndarray, across: np.ndarray, table_z: float, r0: float
) -> tuple[float, float]:
    """A lying cylinder's cross-section from its points: the circle touching the table that fits
    them best (robust least squares), as its centre's offset along ``across`` from ``center`` and
    its radius [m].

    The box of the points is narrow on the side away from the camera (seen obliquely, the far
    silhouette is above the widest line) and its centre is off by the difference; the circle
    through the seen arc is not. The fit is held within ``CIRCLE_BOUND`` of the box's radius
    ``r0`` and of its centre: an arc seen from one side, with noise, fits circles of any size
    (unbounded, it returned radii of metres at 3 mm noise).
    """
    u = (points - center) @ across
    z = points[:, 2] - table_z

    def residual(p: np.ndarray) -> np.ndarray:
        return np.hypot(u - p[0], z - p[1]) - p[1]

    lo, hi = (1.0 - CIRCLE_BOUND) * r0, (1.0 + CIRCLE_BOUND) * r0
    bounds = ([-CIRCLE_BOUND * r0, lo], [CIRCLE_BOUND * r0, hi])
    fit = least_squares(residual, x0=[0.0, r0], bounds=bounds, loss="soft_l1", f_scale=0.002)
    return float(fit.x[0]), float(fit.x[1])


def body_frame_to_true(spec: ObjectSpec, X_belief: np.ndarray, X_true: np.ndarray) -> np.ndarray:
    """The rotation that relabels a belief's body axes as the true object's, (4, 4): the signed
    axis permutation nearest to ``R_belief^T R_true`` (identity for the bottle, whose frame is the
    model's).

    A perceived cuboid's axes are the box's, in whatever order; the plan's goal ``X_goal`` (in the
    belief's frame) is judged as ``X_goal @ body_frame_to_true(...)``, which keeps the goal's
    position (and so the perception's error in it) and expresses its orientation in the true body
    frame. Evaluation only: it reads the true pose.
    """
    T = np.eye(4)
    if spec.is_seen_hull:  # a hull's frame is its own: the whole relation, position included
        return np.linalg.inv(X_belief) @ X_true
    if spec.is_mesh:  # a registered scan's frame is its model's
        return T
    M = X_belief[:3, :3].T @ X_true[:3, :3]
    P = np.zeros((3, 3))
    for col in range(3):
        row = int(np.argmax(np.abs(M[:, col])))
        P[row, col] = np.sign(M[row, col])
    T[:3, :3] = P
    return T


def perceived_tilt_ok(b: Belief, tol_deg: float) -> bool:
    """Whether the belief is upright within ``tol_deg`` (the success test's rule, on the belief)."""
    axes = upright_axes(b.spec.kind, b.spec.extents, b.X_WO[:3, :3])
    return bool(np.degrees(np.arccos(np.clip(axes[:, 2].max(), -1.0, 1.0))) <= tol_deg)


def perceived_success(b: Belief | None, X_goal: np.ndarray, tol_deg: float, goal_m: float) -> bool:
    """The robot's own check after a pivot, on what it sees: the object seen, upright within
    ``tol_deg`` and within ``goal_m`` of the planned goal position (horizontal)."""
    if b is None:
        return False
    return perceived_tilt_ok(b, tol_deg) and bool(
        np.linalg.norm(b.X_WO[:2, 3] - X_goal[:2, 3]) <= goal_m
    )


def belief_errors(obj: ObjectSpec, X_WO: np.ndarray, b: Belief, table_z: float) -> dict[str, float]:
    """The row's ``est_*`` errors of a belief against the true object: those of
    :func:`reorient.perception.estimate.estimate_errors` for the box of the belief (its spec at its
    pose: after the circle fit, the base anchoring), the bottle's up axis from the belief's pose."""
    if b.spec.is_seen_hull:
        return seen_hull_errors(obj, X_WO, b)
    box = object_box(b.spec, b.X_WO)
    R = box.X_WB[:3, :3]
    ext = np.asarray(box.extents, dtype=float)
    vertical = int(np.argmax(np.abs(R[2])))
    horiz = sorted((k for k in range(3) if k != vertical), key=lambda k: -ext[k])
    long_axis = R[:, horiz[0]]
    seen = EstimatedBox(
        center=np.asarray(box.center, dtype=float),
        yaw=float(np.mod(np.arctan2(long_axis[1], long_axis[0]), np.pi)),
        extents=np.array([ext[horiz[0]], ext[horiz[1]], ext[vertical]]),
        points=b.estimate.box.points,
    )
    est = ObjectEstimate(seen, b.estimate.points, b.estimate.label)
    X_est = b.X_WO @ body_frame_to_true(b.spec, b.X_WO, X_WO)  # in the true body frame
    return estimate_errors(obj, X_WO, est, table_z, X_WO_estimated=X_est)


def seen_hull_errors(obj: ObjectSpec, X_WO: np.ndarray, b: Belief) -> dict[str, float]:
    """The errors of the belief in an object with no model against the true object at
    ``X_WO``: the believed shape's volume over the object's (``seen_volume_ratio``), the
    largest distance of the object's surface outside it (``seen_outside_m``, 0 where it holds
    it), and the angle between the believed up axis and the object's own
    (``est_up_error_deg``)."""
    truth = object_model(obj)
    seen = object_model(b.spec)
    V = np.asarray(truth.mesh.vertices) @ X_WO[:3, :3].T + X_WO[:3, 3]
    local = (V - b.X_WO[:3, 3]) @ b.X_WO[:3, :3]  # the object's vertices in the belief's frame
    n = np.asarray(seen.mesh.face_normals)
    d = (n * np.asarray(seen.mesh.triangles_center)).sum(1)
    outside = float(max(0.0, (local @ n.T - d).max()))
    up_true = obj.upright_axes_W(X_WO)
    up_seen = b.X_WO[:3, :3] @ seen.up_axes_O[0]
    angle = float(np.degrees(np.arccos(np.clip((up_true @ up_seen).max(), -1.0, 1.0))))
    return {
        "seen_volume_ratio": float(seen.mesh.volume / truth.mesh.volume),
        "seen_outside_m": outside,
        "est_up_error_deg": angle,
    }
