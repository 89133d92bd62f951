"""Depth images: rendering, the noise model of a structured-light or stereo sensor, and
back-projection to points in world.

Noise model (:class:`DepthNoise`), applied to a rendered depth image in this order:

1. **grazing dropout**: a pixel whose surface is seen at more than ``grazing_deg`` from its
   normal returns no depth (real sensors lose the pattern there); the normal comes from the image's
   own depth gradients;
2. **Gaussian noise** with standard deviation ``sigma_1m * d^2`` at depth ``d`` [m]: the error of
   a stereo or structured-light sensor grows with the square of the distance (``sigma_1m`` is the
   standard deviation at 1 m, the ``--depth-noise MM`` of the command line, in metres here);
3. **quantisation** to ``quantum`` [m] (1 mm: the z16 format of common sensors).

Missing pixels are 0, as a sensor reports them; :func:`backproject` drops them.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


def intrinsics(model: mujoco.MjModel, camera: str, width: int, height: int) -> np.ndarray:
    """The pinhole matrix ``K`` of a MuJoCo camera rendered at ``width`` x ``height``, (3, 3):
    square pixels, ``fy = (height / 2) / tan(fovy / 2)``, principal point at the centre."""
    fovy = np.radians(model.cam_fovy[model.camera(camera).id])
    f = 0.5 * height / np.tan(0.5 * fovy)
    return np.array([[f, 0.0, 0.5 * width], [0.0, f, 0.5 * height], [0.0, 0.0, 1.0]])


def render_depth(renderer: mujoco.Renderer, data: mujoco.MjData, camera: str) -> np.ndarray:
    """The depth image of ``camera`` [m], (height, width): distance along the optical axis."""
    renderer.enable_depth_rendering()
    renderer.update_scene(data, camera=camera)
    depth = np.array(renderer.render(), dtype=float)
    renderer.disable_depth_rendering()
    return depth


def backproject(depth: np.ndarray, K: np.ndarray, X_WC: np.ndarray) -> np.ndarray:
    """World points of the valid pixels (depth > 0) of a depth image, (n, 3) [m].

    Pixel ``(u, v)`` (column, row from the top) at depth ``d`` is, in the camera frame (MuJoCo's:
    looking along -z, +y up), ``((u + 0.5 - cx) d / fx, -(v + 0.5 - cy) d / fy, -d)``.
    """
    p_C = camera_points(depth, K)[depth > 0.0]
    return p_C @ X_WC[:3, :3].T + X_WC[:3, 3]


def camera_points(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Every pixel's point in the camera frame (see :func:`backproject`), (height, width, 3)."""
    return np.stack(_camera_planes(depth, K), -1)


def _camera_planes(depth: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The x, y and z planes of :func:`camera_points`, each (height, width)."""
    h, w = depth.shape
    u, v = np.arange(w), np.arange(h)[:, None]
    return (u + 0.5 - K[0, 2]) * depth / K[0, 0], -(v + 0.5 - K[1, 2]) * depth / K[1, 1], -depth


@dataclass(frozen=True)
class DepthNoise:
    """The sensor's noise (see the module docstring).

    Attributes:
        sigma_1m: Standard deviation of the depth noise at 1 m [m]; it scales with depth squared.
        quantum: Depth resolution [m] (0: none).
        grazing_deg: Pixels seen more obliquely than this return no depth [deg] (90: none lost).
    """

    sigma_1m: float = 0.0
    quantum: float = 0.001
    grazing_deg: float = 80.0

    def __post_init__(self) -> None:
        if self.sigma_1m < 0 or self.quantum < 0 or not 0 < self.grazing_deg <= 90:
            raise ValueError(
                f"depth noise needs sigma_1m >= 0, quantum >= 0 and grazing_deg in (0, 90], got "
                f"{self.sigma_1m}, {self.quantum}, {self.grazing_deg}"
            )

    def apply(self, depth: np.ndarray, K: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A noisy copy of a depth image (0 where a pixel returns nothing)."""
        out = np.array(depth, dtype=float)
        if self.grazing_deg < 90.0:
            out[_grazing(out, K) > np.radians(self.grazing_deg)] = 0.0
        valid = out > 0.0
        if self.sigma_1m > 0.0:
            out[valid] += rng.normal(size=int(valid.sum())) * self.sigma_1m * out[valid] ** 2
        if self.quantum > 0.0:
            out[valid] = np.round(out[valid] / self.quantum) * self.quantum
        return out


def _grazing(depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Angle between each pixel's viewing ray and its surface normal [rad], from the differences
    of the back-projected points (camera frame) to the neighbours on the same surface: along each
    image axis, the smaller of the forward and backward difference, so that a pixel at a
    silhouette takes its normal from its own side. (Central differences span the depth jump there
    and dropped a pixel or two along every far edge of an object: its box came out 3-7 mm short on
    the side away from the camera.)

    Computed on the x, y and z planes of the points, each (height, width) and contiguous: the same
    arithmetic as :func:`camera_points`, ``np.cross`` and ``np.linalg.norm`` over the last axis
    of (height, width, 3) arrays, in the same order, so the same angles bit for bit, at a third
    of the time (the strided length-3 axis made most of it)."""
    P = _camera_planes(depth, K)
    du, dv = _one_sided(P, axis=1), _one_sided(P, axis=0)
    n = (
        du[1] * dv[2] - du[2] * dv[1],
        du[2] * dv[0] - du[0] * dv[2],
        du[0] * dv[1] - du[1] * dv[0],
    )
    norm = _length(n)
    ray_length = np.maximum(_length(P), 1e-12)
    dot = n[0] * (P[0] / ray_length) + n[1] * (P[1] / ray_length) + n[2] * (P[2] / ray_length)
    cos = np.abs(dot) / np.maximum(norm, 1e-12)
    angle = np.arccos(np.clip(cos, 0.0, 1.0))
    angle[(norm == 0.0) | (depth <= 0.0)] = 0.5 * np.pi
    return angle


Planes = tuple[np.ndarray, np.ndarray, np.ndarray]


def _length(p: Planes) -> np.ndarray:
    """Per pixel, the length of the vector with components ``p`` (summed as
    ``np.linalg.norm(..., axis=-1)`` sums a last axis of three)."""
    return np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])


def _one_sided(P: Planes, axis: int) -> Planes:
    """Per pixel, the forward or backward difference of the points ``P`` (x, y, z planes) along
    image ``axis``, whichever is shorter (one-sided at the image's border). A pixel's backward
    difference is its predecessor's forward one, so each length is computed once."""

    def at(s: slice | int) -> tuple[slice | int, ...]:
        return (slice(None),) * axis + (s,)

    d = [np.diff(c, axis=axis) for c in P]
    length = _length((d[0], d[1], d[2]))
    use_back = length[at(slice(None, -1))] < length[at(slice(1, None))]
    out = []
    for c in d:
        o = np.empty(P[0].shape)
        o[at(0)], o[at(-1)] = c[at(0)], c[at(-1)]
        o[at(slice(1, -1))] = np.where(use_back, c[at(slice(None, -1))], c[at(slice(1, None))])
        out.append(o)
    return out[0], out[1], out[2]
