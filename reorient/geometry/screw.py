r"""Screw motions as unit dual quaternions, and screw linear interpolation (ScLERP).

Every rigid displacement is a rotation by :math:`\theta` about a screw axis followed by a
translation :math:`d` along it (Chasles). The axis is stored in Plücker coordinates
:math:`(\mathbf{u}, \mathbf{m})` with :math:`\mathbf{m} = \mathbf{r} \times \mathbf{u}` for any
point :math:`\mathbf{r}` on the axis (Lynch and Park, *Modern Robotics*, 2017, ch. 3). The dual
quaternion arithmetic and ScLERP (Kavan et al., *Dual Quaternions for Rigid Transformation
Blending*, 2006) come from :mod:`pytransform3d.transformations`; this module is the one place where
4x4 poses are converted to and from dual quaternions, in pytransform3d's order
``(pw, px, py, pz, qw, qx, qy, qz)`` (real part, then dual part).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pytransform3d.trajectories as ptr
import pytransform3d.transformations as pt

TIME_SCALINGS: tuple[str, ...] = ("linear", "cubic", "quintic")
"""Valid ``kind`` / ``timing`` values of :func:`time_scaling` and the path functions."""

_UNIT_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class ScrewParameters:
    r"""A screw displacement :math:`(\theta, d, \mathbf{u}, \mathbf{m})` in Plücker coordinates.

    Attributes:
        theta: Rotation angle about the axis [rad].
        d: Translation along the axis [m].
        u: Unit direction of the axis, shape (3,).
        m: Moment :math:`\mathbf{m} = \mathbf{r} \times \mathbf{u}` of the axis, shape (3,) [m].
    """

    theta: float
    d: float
    u: np.ndarray
    m: np.ndarray

    def __post_init__(self) -> None:
        u = np.array(self.u, dtype=float)
        m = np.array(self.m, dtype=float)
        if u.shape != (3,) or m.shape != (3,):
            raise ValueError(f"Expected u and m with shape (3,), got {u.shape} and {m.shape}")
        if abs(np.linalg.norm(u) - 1.0) > _UNIT_TOL:
            raise ValueError(f"Expected a unit axis u, got norm {np.linalg.norm(u):.6g}")
        if abs(float(u @ m)) > _UNIT_TOL * max(1.0, float(np.linalg.norm(m))):
            raise ValueError(f"Expected moment m orthogonal to u, got u . m = {u @ m:.6g}")
        u.setflags(write=False)
        m.setflags(write=False)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "m", m)
        object.__setattr__(self, "theta", float(self.theta))
        object.__setattr__(self, "d", float(self.d))

    @classmethod
    def from_axis_point(
        cls, u: npt.ArrayLike, point: npt.ArrayLike, theta: float, d: float = 0.0
    ) -> ScrewParameters:
        """Screw about the axis with direction ``u`` (normalised here) through ``point`` [m]."""
        axis = np.asarray(u, dtype=float)
        norm = np.linalg.norm(axis)
        if norm == 0.0:
            raise ValueError("Expected a non-zero axis direction u")
        axis = axis / norm
        return cls(theta, d, axis, np.cross(np.asarray(point, dtype=float), axis))

    @property
    def point(self) -> np.ndarray:
        r"""Point on the axis closest to the origin, :math:`\mathbf{u} \times \mathbf{m}` [m]."""
        return np.cross(self.u, self.m)

    @property
    def pitch(self) -> float:
        r"""Pitch :math:`h = d / \theta` [m/rad]; ``inf`` for a pure translation."""
        return np.inf if self.theta == 0.0 else self.d / self.theta

    def scaled(self, s: float) -> ScrewParameters:
        r"""The same axis with :math:`(s\theta, s d)`: the displacement after a fraction ``s``."""
        return ScrewParameters(s * self.theta, s * self.d, self.u, self.m)

    def is_close(self, other: ScrewParameters, atol: float = 1e-9) -> bool:
        """Whether both describe the same displacement, including ``(-θ, -d, -u, -m)``."""
        a, b = dual_quaternion_from_screw(self), dual_quaternion_from_screw(other)
        return bool(np.allclose(a, b, atol=atol) or np.allclose(a, -b, atol=atol))


def _check_unit_dual_quaternion(dq: npt.ArrayLike) -> np.ndarray:
    dq = np.asarray(dq, dtype=float)
    if dq.shape != (8,) or pt.dual_quaternion_requires_renormalization(dq, _UNIT_TOL):
        raise ValueError(
            "Expected unit dual quaternion (pw, px, py, pz, qw, qx, qy, qz) with |p| = 1 and "
            f"p . q = 0, got {np.array2string(dq, precision=4)}"
        )
    return dq


def dual_quaternion_from_screw(screw: ScrewParameters) -> np.ndarray:
    r"""Unit dual quaternion of a screw displacement (Lynch and Park; Kavan et al. 2006).

    .. math::

        D = \left(\cos\tfrac{\theta}{2},\ \sin\tfrac{\theta}{2}\mathbf{u}\right)
          + \epsilon\left(-\tfrac{d}{2}\sin\tfrac{\theta}{2},\
            \tfrac{d}{2}\cos\tfrac{\theta}{2}\mathbf{u} + \sin\tfrac{\theta}{2}\mathbf{m}\right)

    Args:
        screw: Screw parameters, axis in the frame the displacement acts in.

    Returns:
        Dual quaternion ``(pw, px, py, pz, qw, qx, qy, qz)``, shape (8,).
    """
    if screw.theta == 0.0:  # pure translation: pytransform3d takes h = inf and theta = d
        return pt.dual_quaternion_from_screw_parameters(screw.point, screw.u, np.inf, screw.d)
    return pt.dual_quaternion_from_screw_parameters(screw.point, screw.u, screw.pitch, screw.theta)


def screw_from_dual_quaternion(dq: npt.ArrayLike) -> ScrewParameters:
    r"""Screw parameters of a unit dual quaternion, with :math:`\theta \in [0, \pi]`.

    ``dq`` and ``-dq`` give the same parameters. A pure translation gets ``theta = 0``,
    ``m = 0``; the identity gets ``u = (1, 0, 0)``.

    Args:
        dq: Unit dual quaternion ``(pw, px, py, pz, qw, qx, qy, qz)``, shape (8,).

    Returns:
        The screw parameters.

    Raises:
        ValueError: If ``dq`` is not a unit dual quaternion.
    """
    dq = _check_unit_dual_quaternion(dq)
    q, s_axis, h, theta = pt.screw_parameters_from_dual_quaternion(dq)
    s_axis = np.asarray(s_axis, dtype=float)
    if np.isinf(h):  # pytransform3d returns the translation length as theta
        return ScrewParameters(0.0, float(theta), s_axis, np.zeros(3))
    return ScrewParameters(float(theta), float(h * theta), s_axis, np.cross(q, s_axis))


def pose_to_dual_quaternion(X: npt.ArrayLike) -> np.ndarray:
    """Convert a pose ``X_AB``, shape (4, 4), to ``dq_AB``, shape (8,) (pytransform3d order)."""
    return pt.dual_quaternion_from_transform(X)


def dual_quaternion_to_pose(dq: npt.ArrayLike) -> np.ndarray:
    """Convert a unit dual quaternion ``dq_AB``, shape (8,), to the pose ``X_AB``, shape (4, 4)."""
    return pt.transform_from_dual_quaternion(_check_unit_dual_quaternion(dq))


def transform_points(X: npt.ArrayLike, points: npt.ArrayLike) -> np.ndarray:
    """Apply a pose ``X_AB`` to points ``p_B``, shape (..., 3) [m]; returns ``p_A``, same shape."""
    X = np.asarray(X, dtype=float)
    return np.asarray(points, dtype=float) @ X[:3, :3].T + X[:3, 3]


def _check_s(s: npt.ArrayLike, kind: str) -> np.ndarray:
    if kind not in TIME_SCALINGS:
        raise ValueError(
            f"Unknown time scaling {kind!r}; valid choices: {', '.join(TIME_SCALINGS)}"
        )
    s = np.asarray(s, dtype=float)
    if not np.all((s >= 0.0) & (s <= 1.0)):
        raise ValueError(f"Expected path parameter s in [0, 1], got {s}")
    return s


def time_scaling(s: npt.ArrayLike, kind: str = "quintic") -> np.ndarray:
    r"""Time scaling :math:`\sigma(\tau)` from normalised time to the path parameter.

    .. math::

        \sigma_\text{linear} = \tau, \quad \sigma_\text{cubic} = 3\tau^2 - 2\tau^3, \quad
        \sigma_\text{quintic} = 10\tau^3 - 15\tau^4 + 6\tau^5

    Cubic has zero velocity at both ends, quintic also zero acceleration (Lynch and Park, ch. 9).

    Args:
        s: Normalised time :math:`\tau \in [0, 1]`, any shape.
        kind: One of :data:`TIME_SCALINGS`.

    Returns:
        Path parameter in [0, 1], same shape as ``s``.

    Raises:
        ValueError: If ``s`` leaves [0, 1] or ``kind`` is unknown.
    """
    t = _check_s(s, kind)
    if kind == "linear":
        out = t.copy()
    elif kind == "cubic":
        out = t**2 * (3.0 - 2.0 * t)
    else:
        out = t**3 * (10.0 - 15.0 * t + 6.0 * t**2)
    return np.clip(out, 0.0, 1.0)


def time_scaling_derivative(s: npt.ArrayLike, kind: str = "quintic") -> np.ndarray:
    r"""Derivative :math:`d\sigma/d\tau` of :func:`time_scaling`, for velocity feed-forward.

    .. math::

        \sigma'_\text{linear} = 1, \quad \sigma'_\text{cubic} = 6\tau - 6\tau^2, \quad
        \sigma'_\text{quintic} = 30\tau^2 - 60\tau^3 + 30\tau^4

    Divide by the duration [s] to get the path speed [1/s]. Arguments as in :func:`time_scaling`.
    """
    t = _check_s(s, kind)
    if kind == "linear":
        return np.ones_like(t)
    if kind == "cubic":
        return 6.0 * t * (1.0 - t)
    return 30.0 * t**2 * (1.0 - t) ** 2


def sclerp(dq_start: npt.ArrayLike, dq_end: npt.ArrayLike, s: float) -> np.ndarray:
    r"""Screw linear interpolation (Kavan et al. 2006) along the shorter of the two paths.

    .. math::

        D(s) = D_1 D_{12}^s, \qquad D_{12} = D_1^* D_2,

    where :math:`D_2` is first negated if :math:`\mathbf{p}_1 \cdot \mathbf{p}_2 < 0`.

    Args:
        dq_start: Unit dual quaternion :math:`D_1`, shape (8,).
        dq_end: Unit dual quaternion :math:`D_2`, shape (8,).
        s: Path parameter in [0, 1].

    Returns:
        Interpolated unit dual quaternion, shape (8,).
    """
    d1 = _check_unit_dual_quaternion(dq_start)
    d2 = _check_unit_dual_quaternion(dq_end)
    _check_s(s, "linear")
    if d1[:4] @ d2[:4] < 0.0:
        d2 = -d2
    return pt.dual_quaternion_sclerp(d1, d2, float(s))


def _check_n(n: int) -> None:
    if int(n) != n or n < 2:
        raise ValueError(f"Expected n >= 2 path points, got {n}")


def sclerp_path(
    dq_start: npt.ArrayLike, dq_end: npt.ArrayLike, n: int, timing: str = "quintic"
) -> np.ndarray:
    r"""``n`` ScLERP poses with :math:`s_i = \sigma(i / (n - 1))`; returns shape (n, 8).

    The same interpolation as :func:`sclerp` at each :math:`s_i` (shorter path included), done by
    pytransform3d's batch ScLERP in one call, since the single-pose function re-derives the screw
    of :math:`D_{12}` and re-checks its inputs every time and a rigid pivot plans several such
    paths; the two agree to rounding error (see docs/history.md, ScLERP in batch).
    """
    _check_n(n)
    s = time_scaling(np.linspace(0.0, 1.0, int(n)), timing)
    d1 = _check_unit_dual_quaternion(dq_start)
    d2 = _check_unit_dual_quaternion(dq_end)
    if d1[:4] @ d2[:4] < 0.0:  # the shorter path, as in sclerp
        d2 = -d2
    k = len(s)
    return ptr.dual_quaternions_sclerp(np.tile(d1, (k, 1)), np.tile(d2, (k, 1)), s)


def dual_quaternions_to_poses(dqs: npt.ArrayLike) -> np.ndarray:
    """Convert unit dual quaternions, shape (n, 8), to poses, shape (n, 4, 4).

    Each row is checked as :func:`dual_quaternion_to_pose` checks it, then all are converted by
    pytransform3d's batch ``transforms_from_dual_quaternions``.
    """
    dq = np.asarray(dqs, dtype=float)
    if dq.ndim != 2 or dq.shape[1] != 8:
        raise ValueError(f"Expected dual quaternions of shape (n, 8), got {dq.shape}")
    # pytransform3d's per-row test (dual_quaternion_requires_renormalization) in one pass: the
    # squared norm D D* = (|p|^2, 2 p.q) must be (1, 0); calling it per row cost 0.4 ms a row,
    # a fifth of a rigid scene's wall time (see docs/history.md, Batch unit check).
    p, q = dq[:, :4], dq[:, 4:]
    bad = (np.abs(np.einsum("ij,ij->i", p, p) - 1.0) > _UNIT_TOL) | (
        np.abs(2.0 * np.einsum("ij,ij->i", p, q)) > _UNIT_TOL
    )
    if bad.any():
        _check_unit_dual_quaternion(dq[np.flatnonzero(bad)[0]])  # raises, naming the row's value
    return ptr.transforms_from_dual_quaternions(dq)


def screw_path(
    X_start: npt.ArrayLike, screw: ScrewParameters, n: int, timing: str = "quintic"
) -> np.ndarray:
    r"""Poses along a world-frame screw applied to a start pose.

    .. math::

        X(s) = S(s\theta, s d)\, X_\text{start}, \qquad s = \sigma(i / (n - 1))

    Args:
        X_start: Start pose ``X_WO``, shape (4, 4).
        screw: Screw about a fixed axis in the world frame W.
        n: Number of poses, at least 2.
        timing: One of :data:`TIME_SCALINGS`.

    Returns:
        Poses ``X_WO(s_i)``, shape (n, 4, 4).
    """
    _check_n(n)
    dq_start = pose_to_dual_quaternion(X_start)
    s = time_scaling(np.linspace(0.0, 1.0, int(n)), timing)
    return np.array(
        [
            dual_quaternion_to_pose(
                pt.concatenate_dual_quaternions(
                    dual_quaternion_from_screw(screw.scaled(float(si))), dq_start
                )
            )
            for si in s
        ]
    )
