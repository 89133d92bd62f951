"""From a depth image to per-object estimates, and their errors against the true poses.

:func:`estimate_objects` renders a camera, adds the sensor's noise, back-projects, removes the
table, segments (``geometric``: Euclidean clusters, no simulator labels; ``render``: the renderer's
segmentation image, privileged) and fits a gravity-aligned box to each segment (a scan's mesh is
registered to it by :mod:`reorient.perception.perceive`). :func:`match_estimates` pairs estimates
with the scene's objects (nearest box centre), and :func:`estimate_errors` gives the row keys of
the perception issue: ``est_center_error_m``, ``est_yaw_error_deg``, ``est_up_error_deg``,
``est_extent_error_m`` (the largest side error) and ``est_turn_error_deg`` (the whole
orientation, the object's symmetry removed).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from reorient.geometry.mesh_object import object_model, symmetric_angle_deg
from reorient.geometry.objects import ObjectSpec, object_box
from reorient.perception.depth import DepthNoise, backproject, intrinsics, render_depth
from reorient.perception.fit import EstimatedBox, gravity_aligned_box
from reorient.perception.segment import (
    cluster_points,
    remove_table,
    render_labels,
    split_touching,
    table_tolerance,
)
from reorient.sim.cameras import camera_pose
from reorient.sim.scene import Scene

#: The segmenters: geometric (no simulator labels) and the renderer's labels (privileged).
SEGMENTERS = ("geometric", "render")
#: An estimate farther than this from every object's box centre matches none [m].
MATCH_DISTANCE = 0.05


@dataclass(frozen=True)
class ObjectEstimate:
    """One segment's estimate.

    Attributes:
        box: The gravity-aligned box.
        points: The segment's points, (n, 3) [m].
        label: The object index the renderer's labels gave (``render`` segmenter), else -1.
    """

    box: EstimatedBox
    points: np.ndarray
    label: int = -1


def estimate_objects(
    scene: Scene,
    data: mujoco.MjData,
    renderer: mujoco.Renderer,
    noise: DepthNoise,
    rng: np.random.Generator,
    camera: str = "overhead",
    segmenter: str = "geometric",
) -> list[ObjectEstimate]:
    """Estimates of the objects seen by ``camera`` now (see the module docstring)."""
    if segmenter not in SEGMENTERS:
        raise ValueError(f"Unknown segmenter {segmenter!r}; valid: {SEGMENTERS}")
    depth = render_depth(renderer, data, camera)
    K = intrinsics(scene.model, camera, renderer.width, renderer.height)
    noisy = noise.apply(depth, K, rng)
    X_WC = camera_pose(scene.model, data, camera)
    points = backproject(noisy, K, X_WC)
    labels = None
    if segmenter == "render":
        labels = render_labels(renderer, data, camera, scene.body_ids)[noisy > 0.0]
    return fit_segments(points, scene.table_z, labels, len(scene.objects))


def fit_segments(
    points: np.ndarray,
    table_z: float,
    labels: np.ndarray | None,
    n_objects: int,
    pixel: float = 0.0,
) -> list[ObjectEstimate]:
    """Remove the table from ``points`` (n, 3), segment the rest and fit a box to each segment.

    Args:
        points: World points of one or more cameras [m].
        table_z: Height of the table top [m].
        labels: Per point, the object index the renderer's segmentation gives (-1: none), for
            the ``render`` segmenter; None: the ``geometric`` segmenter (Euclidean clusters).
        n_objects: Objects in the scene (the labels' range).
        pixel: The width of a pixel at the objects' distance [m] (see
            :func:`reorient.perception.fit.gravity_aligned_box`).
    """
    tol = table_tolerance(points, table_z)  # from the whole cloud, table included
    if labels is None:
        clusters = cluster_points(remove_table(points, table_z, tol))
        segments = [(c, -1) for c in split_touching(clusters, n_objects, table_z, tol)]
    else:
        segments = []
        for i in range(n_objects):
            pts = remove_table(points[labels == i], table_z, tol)
            if len(pts) >= 3:
                segments.append((pts, i))
    out = []
    for pts, label in segments:
        try:
            box = gravity_aligned_box(pts, table_z, pixel=pixel)
        except ValueError:  # a sliver seen edge-on: no box
            continue
        out.append(ObjectEstimate(box, pts, label))
    return out


def match_estimates(
    scene: Scene, data: mujoco.MjData, estimates: Sequence[ObjectEstimate]
) -> list[ObjectEstimate | None]:
    """Per object of the scene, its estimate (by label, else the nearest box centre within
    ``MATCH_DISTANCE`` in the table plane), or None: not seen (occluded, off the image)."""
    out: list[ObjectEstimate | None] = []
    for i, obj in enumerate(scene.objects):
        centre = object_box(obj, scene.object_pose(data, i)).center[:2]
        labelled = [e for e in estimates if e.label == i]
        pool = labelled or [e for e in estimates if e.label < 0]
        near = min(pool, key=lambda e: np.linalg.norm(e.box.center[:2] - centre), default=None)
        ok = near is not None and np.linalg.norm(near.box.center[:2] - centre) <= MATCH_DISTANCE
        out.append(near if ok else None)
    return out


def _horizontal_yaw(v: np.ndarray) -> float:
    return float(np.arctan2(v[1], v[0]))


def estimate_errors(
    obj: ObjectSpec,
    X_WO: np.ndarray,
    est: ObjectEstimate,
    table_z: float,
    X_WO_estimated: np.ndarray | None = None,
) -> dict[str, float]:
    """The estimate's errors against the object's true pose ``X_WO``.

    ``est_center_error_m``: horizontal distance between the box centres; ``est_yaw_error_deg``:
    between the longer horizontal sides, modulo 180 deg; ``est_extent_error_m``: the largest
    difference of the sorted horizontal sides and of the heights; ``est_up_error_deg``: between
    the estimated and true up axes (a primitive's longest side, either way round; a scan's up
    axis from ``X_WO_estimated``, its estimated pose, which a scan's errors need);
    ``est_turn_error_deg`` (with ``X_WO_estimated``, in the true body frame): the angle
    between the estimated and true orientations with the object's symmetry removed
    (:func:`reorient.geometry.mesh_object.symmetric_angle_deg`: the bottle's turn about its own
    axis included, modulo its half turn), else NaN.

    Raises:
        ValueError: For a scan without ``X_WO_estimated``.
    """
    true = object_box(obj, X_WO)
    R = true.X_WB[:3, :3]
    ext = np.asarray(true.extents)
    vertical = int(np.argmax(np.abs(R[2])))
    horiz = [k for k in range(3) if k != vertical]
    long_k = max(horiz, key=lambda k: ext[k])
    true_sides = sorted(ext[horiz], reverse=True)
    yaw_err = np.degrees(np.angle(np.exp(2j * (est.box.yaw - _horizontal_yaw(R[:, long_k]))))) / 2
    extent_err = max(
        abs(est.box.extents[0] - true_sides[0]),
        abs(est.box.extents[1] - true_sides[1]),
        abs(est.box.extents[2] - ext[vertical]),
    )
    up_true = obj.upright_axes_W(X_WO)[0]
    if obj.is_mesh:
        if X_WO_estimated is None:
            raise ValueError(f"the errors of a {obj.kind} need its registered pose")
        up_est = X_WO_estimated[:3, :3] @ object_model(obj).up_axes_O[0]
        up_err = np.degrees(np.arccos(np.clip(up_est @ up_true, -1.0, 1.0)))
    else:
        # The longest of the box's three sides is the up axis of a lying cuboid or cylinder.
        axes = [est.box.X_WB[:3, 0], est.box.X_WB[:3, 1], np.array([0.0, 0.0, 1.0])]
        up_est = axes[int(np.argmax(est.box.extents))]
        up_err = np.degrees(np.arccos(np.clip(abs(up_est @ up_true), 0.0, 1.0)))
    return {
        "est_center_error_m": float(np.linalg.norm(est.box.center[:2] - true.center[:2])),
        "est_yaw_error_deg": float(abs(yaw_err)),
        "est_up_error_deg": float(up_err),
        "est_extent_error_m": float(extent_err),
        "est_turn_error_deg": (
            float("nan")
            if X_WO_estimated is None
            else symmetric_angle_deg(obj, X_WO_estimated[:3, :3], X_WO[:3, :3])
        ),
    }
