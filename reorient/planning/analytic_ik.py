"""Closed-form inverse kinematics of the Panda's ``tcp`` site, vectorised in numpy.

The 7-joint arm is redundant: with joint 7 fixed at a chosen value ``q7`` (the redundancy
parameter of He & Liu, "Analytical Inverse Kinematics for Franka Emika Panda -- a Geometrical
Solver for 7-DOF Manipulators with Unconventional Design", ICCSE 2021) the remaining six joints
follow in closed form. For a flange pose :math:`(R_F, p_F)`:

.. math::

    x_6 &= R_F (\\cos q_7, -\\sin q_7, 0)^T, \\qquad y_6 = -z_F, \\qquad
    p_6 = p_F - d_F z_F - a_7 x_6, \\qquad v = p_2 - p_6, \\\\
    \\cos\\theta_{246} &= \\frac{L_{24}^2 + L_{46}^2 - |v|^2}{2 L_{24} L_{46}}, \\qquad
    q_4 = q_4^{\\circ} \\mp (\\pi - \\theta_{246}), \\\\
    r \\sin(q_6 + \\Phi) &= D(q_4), \\qquad \\Phi = \\operatorname{atan2}(v \\cdot y_6,
    v \\cdot x_6), \\quad r = \\| (v \\cdot x_6, v \\cdot y_6) \\|,

with :math:`p_2` the shoulder (the common point of the axes of joints 1 and 2, ``D1`` above the
base), :math:`L_{24}` and :math:`L_{46}` the fixed distances from the elbow (frame 4's origin) to
the shoulder and to the wrist centre :math:`p_6`, :math:`q_4^{\\circ}` the elbow angle of the
straight arm, and :math:`D(q_4) = v \\cdot z_5` the component of the wrist-to-shoulder vector along
joint 5's axis, fixed by the elbow angle. Joint 5's axis :math:`z_5 = \\sin q_6 \\, x_6 +
\\cos q_6 \\, y_6` and :math:`v` span the elbow's plane, which gives the axes of frames 4 and 3,
hence :math:`z_3 = (\\sin q_2 \\cos q_1, \\sin q_2 \\sin q_1, \\cos q_2)` (two shoulder solutions,
:math:`(q_1, q_2, q_3)` and :math:`(q_1 \\pm \\pi, -q_2, q_3 \\pm \\pi)`) and :math:`q_3`,
:math:`q_5` from ``atan2`` of the axes of neighbouring frames. On joint 1's axis (:math:`q_2 = 0`)
only :math:`q_1 + q_3` is fixed; it is split evenly between them.

Branches: He & Liu (and their code's "full" solver) keep the elbow bent (:math:`q_4 < q_4^{\\circ}
\\approx -0.467` rad) and return 4 branches: 2 roots of the wrist equation for :math:`q_6` times
2 shoulder solutions. The Panda's joint 4 also reaches past the straight arm (up to -0.0698 rad),
a second elbow root near full reach, so this solver returns 8: branch
``b = 4 * elbow + 2 * wrist + shoulder`` (see :class:`AnalyticIKResult`); branches 0 to 3 are He &
Liu's, in their order.

Unlike He & Liu's code, rows out of the joint limits are returned (marked not valid) rather than
dropped, and angles are shifted by multiples of 2 pi into the limits (joint 6's range reaches past
pi). Poses are in the frame of the robot's base (link0), which is the world frame of both
``panda_spec()`` and the scene (the base stands at the world origin), i.e. the frame of
``PandaIK.fk``. Everything is vectorised over poses, ``q7`` values and branches: no Python loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from reorient.sim.panda import TCP_OFFSET, arm_joint_limits, panda_spec

# Modified (Craig) Denavit-Hartenberg parameters of the Franka datasheet [m, rad]: the transform
# from frame i-1 to frame i is RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i).
D1 = 0.333
D3 = 0.316
A4 = 0.0825
A5 = -0.0825
D5 = 0.384
A7 = 0.088
#: Distance from frame 7 to the flange along z_7 [m].
D_FLANGE = 0.107
#: Columns a_{i-1} [m], d_i [m], alpha_{i-1} [rad] of joints 1 to 7.
DH_A = np.array([0.0, 0.0, 0.0, A4, A5, 0.0, A7])
DH_D = np.array([D1, 0.0, D3, 0.0, D5, 0.0, 0.0])
DH_ALPHA = 0.5 * np.pi * np.array([0.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0])
for _column in (DH_A, DH_D, DH_ALPHA):
    _column.setflags(write=False)

#: Rotation of the hand (and tcp) about the flange's z [rad]: -45 deg as the Menagerie model
#: writes it (quaternion 0.9238795, 0, 0, -0.3826834), which is -pi/4 + 3.5e-8 rad; this value
#: keeps the closed form exact to MuJoCo's forward kinematics.
HAND_ANGLE = -2.0 * math.atan2(0.3826834, 0.9238795)


def _about_z(angle: float, offset: float) -> np.ndarray:
    """Read-only (4, 4) transform: rotation by ``angle`` [rad] about z, then ``offset`` [m]
    along z."""
    c, s = math.cos(angle), math.sin(angle)
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[2, 3] = offset
    X.setflags(write=False)
    return X


#: Pose of the tcp (the Franka hand frame) in the flange frame, ``X_FG`` (4, 4): a rotation by
#: ``HAND_ANGLE`` (-45 deg) about z and ``TCP_OFFSET`` (0.1034 m) along z. Read-only.
X_FLANGE_TCP = _about_z(HAND_ANGLE, TCP_OFFSET)
#: Its inverse, ``X_GF`` (4, 4). Read-only.
X_TCP_FLANGE = _about_z(-HAND_ANGLE, -TCP_OFFSET)

#: Number of branches per pose and q7 value: elbow (2) x wrist (2) x shoulder (2).
N_BRANCHES = 8
#: Shoulder (joint 2 axis meets joint 1 axis) in the base frame [m].
_P2 = np.array([0.0, 0.0, D1])
_L24 = math.hypot(A4, D3)  # shoulder to elbow
_L46 = math.hypot(A5, D5)  # elbow to wrist centre
#: Elbow angle of the straight arm (shoulder, elbow and wrist centre aligned) [rad], -0.467.
Q4_STRAIGHT = math.atan2(D3, A4) - math.atan2(D5, A5)
_ROUND = 1e-12  # |cos| or |sin| beyond 1 by this much is rounding, beyond it no solution
_SINGULAR = 1e-12  # sin q2 below this: z_3 on joint 1's axis, q1 and q3 turn together
_ORTHO_TOL = 1e-6  # how far a pose's rotation may be from orthonormal


@dataclass(frozen=True, eq=False)
class AnalyticIKResult:
    """Every closed-form IK branch for ``n`` poses and ``m`` values of joint 7.

    Branch ``b = 4 * elbow + 2 * wrist + shoulder``:

    - ``elbow`` 0: the elbow bent (``q4 < Q4_STRAIGHT``, He & Liu's); 1: past straight
      (``q4 > Q4_STRAIGHT``, within the Panda's limits only close to full reach);
    - ``wrist`` 0: ``q6 = pi - Theta - Phi``; 1: ``q6 = Theta - Phi``, the two roots of the wrist
      equation (:math:`\\Theta = \\arcsin(D / r)`, module docstring);
    - ``shoulder`` 0: ``q2 >= 0``; 1: the same arm with ``q1`` turned by pi and ``q2`` negated.

    Attributes:
        q: Configurations, shape (n, m, 8, 7) [rad]; NaN rows where the branch has no real
            solution (out of reach). Rows out of the joint limits are kept (``valid`` False);
            angles are shifted by a multiple of 2 pi where that brings them within the limits.
        valid: Shape (n, m, 8): the row is a real solution at least ``limit_margin`` from every
            joint limit.
    """

    q: np.ndarray
    valid: np.ndarray

    def solutions(self, i: int = 0) -> np.ndarray:
        """The valid configurations of pose ``i`` over all q7 values and branches, shape (k, 7)
        [rad], ordered by q7 value, then branch."""
        return self.q[i][self.valid[i]]


@lru_cache(maxsize=1)
def _model_limits() -> tuple[np.ndarray, np.ndarray]:
    """Joint limits of the compiled model (7,), (7,) [rad], compiled once."""
    return arm_joint_limits(panda_spec().compile())


def joint_limits(
    lower: npt.ArrayLike | None = None, upper: npt.ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper arm joint limits, each shape (7,) [rad]: the given ones, checked, or the
    model's (``arm_joint_limits(panda_spec().compile())``, as ``PandaIK`` reads them) for None.

    Raises:
        ValueError: If a limit is not a finite (7,) array or ``lower`` exceeds ``upper``.
    """
    lo_m, hi_m = _model_limits()
    lo = np.array(lo_m if lower is None else lower, dtype=float)
    hi = np.array(hi_m if upper is None else upper, dtype=float)
    for name, x in (("lower", lo), ("upper", hi)):
        if x.shape != (7,) or not np.isfinite(x).all():
            raise ValueError(f"Expected {name} as 7 finite joint limits, got shape {x.shape}")
    if np.any(lo > hi):
        raise ValueError(f"Expected lower <= upper for every joint, got {lo} and {hi}")
    return lo, hi


def q7_grid(
    m: int,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    margin: float = 0.01,
) -> np.ndarray:
    """``m`` evenly spaced values of joint 7 within its limits narrowed by ``margin``.

    The values are the centres of ``m`` equal cells of ``[lower[6] + margin, upper[6] - margin]``,
    so each is strictly inside and passes the limit check of :func:`solve_tcp`.

    Args:
        m: Number of values, at least 1.
        lower: Lower joint limits (7,) [rad]; None: the model's.
        upper: Upper joint limits (7,) [rad]; None: the model's.
        margin: Distance kept from both limits [rad], non-negative.

    Returns:
        Shape (m,) [rad], increasing.
    """
    if int(m) != m or m < 1:
        raise ValueError(f"Expected m as a positive integer, got {m}")
    if not margin >= 0:
        raise ValueError(f"Expected a non-negative margin, got {margin}")
    lo, hi = joint_limits(lower, upper)
    a, b = lo[6] + margin, hi[6] - margin
    if a > b:
        raise ValueError(f"margin {margin} leaves nothing of joint 7's range [{lo[6]}, {hi[6]}]")
    return a + (np.arange(int(m)) + 0.5) * ((b - a) / m)


def _dh(alpha: np.ndarray, a: np.ndarray, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Modified DH transforms RotX(alpha) TransX(a) RotZ(theta) TransZ(d), shape (..., 4, 4)."""
    alpha, a, theta, d = np.broadcast_arrays(alpha, a, theta, d)
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    T = np.zeros((*theta.shape, 4, 4))
    T[..., 0, :] = np.stack([ct, -st, np.zeros_like(ct), a], axis=-1)
    T[..., 1, :] = np.stack([st * ca, ct * ca, -sa, -sa * d], axis=-1)
    T[..., 2, :] = np.stack([st * sa, ct * sa, ca, ca * d], axis=-1)
    T[..., 3, 3] = 1.0
    return T


def _joint_array(q: npt.ArrayLike) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != 7:
        raise ValueError(f"Expected q of shape (..., 7), got {q.shape}")
    return q


def flange_fk(q: npt.ArrayLike) -> np.ndarray:
    """Flange poses in the base frame, ``X_WF``, at arm configurations ``q``.

    Args:
        q: Shape (..., 7) [rad].

    Returns:
        Shape (..., 4, 4).
    """
    q = _joint_array(q)
    T = _dh(DH_ALPHA, DH_A, q, DH_D)  # (..., 7, 4, 4)
    X = T[..., 0, :, :]
    for i in range(1, 7):
        X = X @ T[..., i, :, :]
    X[..., :3, 3] += D_FLANGE * X[..., :3, 2]  # the flange: D_FLANGE along z_7
    return X


def tcp_fk(q: npt.ArrayLike) -> np.ndarray:
    """Tcp poses in the base frame, ``X_WG``, at arm configurations ``q``: what ``PandaIK.fk``
    computes with MuJoCo, for any batch shape.

    Args:
        q: Shape (..., 7) [rad].

    Returns:
        Shape (..., 4, 4).
    """
    return flange_fk(q) @ X_FLANGE_TCP


def _poses(X: npt.ArrayLike, name: str) -> np.ndarray:
    """``X`` as (n, 4, 4) rigid transforms (a single (4, 4) is n = 1), else ValueError."""
    X = np.asarray(X, dtype=float)
    if X.ndim == 2:
        X = X[None]
    if X.ndim != 3 or X.shape[1:] != (4, 4) or len(X) == 0:
        raise ValueError(f"Expected {name} of shape (4, 4) or (n, 4, 4), got {X.shape}")
    if not np.isfinite(X).all():
        raise ValueError(f"Expected finite poses in {name}")
    R = X[:, :3, :3]
    ortho = np.abs(np.swapaxes(R, 1, 2) @ R - np.eye(3)).max(axis=(1, 2))
    bottom = np.abs(X[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    bad = (ortho > _ORTHO_TOL) | (np.linalg.det(R) < 0) | (bottom > _ORTHO_TOL)
    if bad.any():
        raise ValueError(
            f"Expected rigid transforms in {name} (orthonormal, right-handed rotation, last row "
            f"0 0 0 1), pose {int(np.argmax(bad))} is not"
        )
    return X


def _q7_values(q7: npt.ArrayLike) -> np.ndarray:
    q7 = np.asarray(q7, dtype=float)
    if q7.ndim == 0:
        q7 = q7[None]
    if q7.ndim != 1 or len(q7) == 0 or not np.isfinite(q7).all():
        raise ValueError(f"Expected q7 as finite values of shape (m,), got shape {q7.shape}")
    return q7


# The solver keeps vectors component-first, shape (3, ...), and configurations joint-first,
# shape (7, ...): numpy's inner loops then run over the long batch axes, not over 3 or 7 numbers.


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products of component-first vectors (3, ...) -> (...)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of component-first vectors (3, ...) -> (3, ...)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _in_range(x: np.ndarray) -> np.ndarray:
    """``x`` clipped to [-1, 1] where it exceeds it by rounding only, NaN where by more."""
    return np.where(np.abs(x) <= 1.0 + _ROUND, np.clip(x, -1.0, 1.0), np.nan)


def _wrist_centre(R_F: np.ndarray, p_F: np.ndarray, q7: np.ndarray) -> tuple[np.ndarray, ...]:
    """Axes x_6, y_6 (3, n, m) of frame 6 and the vector v = p_2 - p_6 (3, n, m) [m] from the
    wrist centre to the shoulder, for flange rotations (n, 3, 3), positions (n, 3), q7 (m,)."""
    c, s = np.cos(q7), np.sin(q7)
    x_F, y_F, z_F = (R_F[:, :, k].T[:, :, None] for k in range(3))  # (3, n, 1)
    x6 = c * x_F - s * y_F
    y6 = np.broadcast_to(-z_F, x6.shape)
    p6 = (p_F - D_FLANGE * R_F[:, :, 2]).T[:, :, None] - A7 * x6
    return x6, y6, _P2[:, None, None] - p6


def _elbow(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Elbow angles q4 (n, m, 2) [rad] (bent, past straight) for wrist-to-shoulder vectors
    v (3, n, m), with the components of v along x_4 and z_5 = y_4 in frame 4, each (n, m, 2)."""
    cos246 = (_L24**2 + _L46**2 - _dot(v, v)) / (2.0 * _L24 * _L46)
    bend = np.pi - np.arccos(_in_range(cos246))  # 0 for the straight arm
    q4 = Q4_STRAIGHT + np.stack([-bend, bend], axis=-1)
    c, s = np.cos(q4), np.sin(q4)
    # v in frame 4: -(a5, d5) - RotZ(-q4) (a4, d3), the elbow's plane being z_4 = 0
    v_x4 = -A5 - (A4 * c + D3 * s)
    v_z5 = -D5 - (-A4 * s + D3 * c)
    return q4, v_x4, v_z5


def _wrist(v: np.ndarray, x6: np.ndarray, y6: np.ndarray, v_z5: np.ndarray) -> np.ndarray:
    """Both roots q6 (n, m, 2, 2) [rad] per elbow of v . z_5 = v_z5, z_5 = sin q6 x_6 +
    cos q6 y_6: r sin(q6 + Phi) = v_z5."""
    vx, vy = _dot(v, x6), _dot(v, y6)
    phi = np.arctan2(vy, vx)[..., None]
    theta = np.arcsin(_in_range(v_z5 / np.hypot(vx, vy)[..., None]))
    return np.stack([np.pi - theta - phi, theta - phi], axis=-1)


def _half_turn(a: np.ndarray) -> np.ndarray:
    """The angles ``a + pi`` (in (-pi, pi] for ``a`` there)."""
    return np.where(a < 0.0, a + np.pi, a - np.pi)


def _shoulder(z3: np.ndarray, x3: np.ndarray) -> tuple[np.ndarray, ...]:
    """Joints 1, 2 and 3 (..., 2) [rad], both shoulder solutions, for the axes z_3 and x_3
    (3, ...): z_3 = (s2 c1, s2 s1, c2), and x_3 = (c3, 0, s3) in frame 2, whose axes are
    x_2 = (c1 c2, s1 c2, -s2) and z_2 = (-s1, c1, 0). The second solution (q1 + pi, -q2,
    q3 + pi) turns x_2 and z_2 over. On joint 1's axis (q2 = 0) only q1 + q3 is fixed: it is
    split evenly between them."""
    rho = np.hypot(z3[0], z3[1])  # sin q2
    singular = rho <= _SINGULAR
    q2 = np.arctan2(rho, z3[2])
    safe = np.where(singular, 1.0, rho)
    c1 = np.where(singular, 1.0, z3[0] / safe)  # q1 = 0 on the axis, first
    s1 = np.where(singular, 0.0, z3[1] / safe)
    q3 = np.arctan2(c1 * x3[1] - s1 * x3[0], z3[2] * (c1 * x3[0] + s1 * x3[1]) - rho * x3[2])
    q1 = np.where(singular, 0.5 * q3, np.arctan2(z3[1], z3[0]))
    q3 = np.where(singular, 0.5 * q3, q3)
    return tuple(
        np.stack([a, b], axis=-1)
        for a, b in ((q1, _half_turn(q1)), (q2, -q2), (q3, _half_turn(q3)))
    )


def _branches(R_F: np.ndarray, p_F: np.ndarray, q7: np.ndarray) -> np.ndarray:
    """Every branch, joint-first (7, n, m, 2, 2, 2) [rad] (elbow, wrist, shoulder), for flange
    poses (R_F, p_F) and q7 (m,), before wrapping into the limits."""
    x6, y6, v = _wrist_centre(R_F, p_F, q7)  # (3, n, m)
    q4, v_x4, v_z5 = _elbow(v)  # (n, m, 2): elbow
    q6 = _wrist(v, x6, y6, v_z5)  # (n, m, 2, 2): elbow, wrist
    s6, c6 = np.sin(q6), np.cos(q6)
    x6e, y6e, ve = x6[..., None, None], y6[..., None, None], v[..., None, None]
    z5 = s6 * x6e + c6 * y6e  # (3, n, m, 2, 2)
    x5 = c6 * x6e - s6 * y6e
    x4 = (ve - v_z5[..., None] * z5) / v_x4[..., None]
    z4 = _cross(x4, z5)
    c4, s4 = np.cos(q4)[..., None], np.sin(q4)[..., None]
    x3 = c4 * x4 - s4 * z5  # frame 3 in frame 4: x_3 = (c4, -s4, 0), z_3 = (s4, c4, 0)
    z3 = s4 * x4 + c4 * z5
    q5 = np.arctan2(-_dot(x5, z4), _dot(x5, x4))  # x_5 = (c5, 0, -s5) in frame 4
    q1, q2, q3 = _shoulder(z3, x3)  # (n, m, 2, 2, 2): elbow, wrist, shoulder
    q = np.empty((7, *q1.shape))
    q[0], q[1], q[2], q[3] = q1, q2, q3, q4[..., None, None]
    q[4], q[5], q[6] = q5[..., None], q6[..., None], q7[:, None, None, None]
    return q


def _wrap_and_check(
    q: np.ndarray, lower: np.ndarray, upper: np.ndarray, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Shift angles of joint-first configurations q (7, ...) by multiples of 2 pi into the
    limits (narrowed by ``margin``) where that brings them in; NaN the configurations with a
    NaN; return them and whether each is within the limits (...)."""
    lo = lower.reshape(7, *[1] * (q.ndim - 1))
    hi = upper.reshape(lo.shape)

    def clear(x: np.ndarray) -> np.ndarray:  # as PandaIK.clear_of_limits, per joint
        return np.minimum(x - lo, hi - x) >= margin

    ok = clear(q)  # False for NaN
    # the representative in [lower + margin, lower + margin + 2 pi) (np.mod is much slower)
    shifted = q - 2.0 * np.pi * np.floor((q - lo - margin) / (2.0 * np.pi))
    shift = ~ok & clear(shifted)
    q = np.where(shift, shifted, q)
    q = np.where(np.isnan(q).any(axis=0), np.nan, q)
    return q, (ok | shift).all(axis=0)


def solve_flange(
    X_WF: npt.ArrayLike,
    q7: npt.ArrayLike,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    limit_margin: float = 0.01,
) -> AnalyticIKResult:
    """Every closed-form IK branch putting the flange at ``X_WF``: :func:`solve_tcp` without the
    tcp offset (``X_WF = X_WG @ X_TCP_FLANGE``).

    Args:
        X_WF: Flange poses in the base (world) frame, shape (n, 4, 4), or one pose (4, 4).
        q7: Values of joint 7 [rad], shape (m,) (a scalar is m = 1).
        lower: Lower joint limits (7,) [rad]; None: the model's.
        upper: Upper joint limits (7,) [rad]; None: the model's.
        limit_margin: A solution closer than this to a joint limit is not valid [rad].

    Returns:
        The configurations (n, m, 8, 7) [rad] and their validity (n, m, 8).

    Raises:
        ValueError: As :func:`solve_tcp`.
    """
    X = _poses(X_WF, "X_WF")
    q7 = _q7_values(q7)
    return _solved(X, q7, len(q7), lower, upper, limit_margin)


def _solved(
    X: np.ndarray,
    q7: np.ndarray,
    m: int,
    lower: npt.ArrayLike | None,
    upper: npt.ArrayLike | None,
    limit_margin: float,
) -> AnalyticIKResult:
    """The branches of flange poses ``X`` (n, 4, 4) at ``q7``, shaped (n, m, 8, ...): ``q7`` is
    (m,) for every pose with every value, or (n, 1) for one value per pose (m = 1)."""
    lo, hi = joint_limits(lower, upper)
    if not limit_margin >= 0:
        raise ValueError(f"Expected a non-negative limit_margin, got {limit_margin}")
    with np.errstate(invalid="ignore", divide="ignore"):
        q, valid = _wrap_and_check(_branches(X[:, :3, :3], X[:, :3, 3], q7), lo, hi, limit_margin)
    shape = (len(X), m, N_BRANCHES)
    return AnalyticIKResult(np.moveaxis(q, 0, -1).reshape(*shape, 7), valid.reshape(shape))


def solve_tcp(
    X_WG: npt.ArrayLike,
    q7: npt.ArrayLike,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    limit_margin: float = 0.01,
) -> AnalyticIKResult:
    """Every closed-form IK branch putting the tcp at ``X_WG``, for each value of joint 7.

    Vectorised over poses, q7 values and the 8 branches (:class:`AnalyticIKResult`).

    Args:
        X_WG: Tcp poses in the base (world) frame, shape (n, 4, 4), or one pose (4, 4) (n = 1).
        q7: Values of joint 7 [rad], shape (m,) (a scalar is m = 1), e.g. :func:`q7_grid`.
        lower: Lower joint limits (7,) [rad]; None: the model's.
        upper: Upper joint limits (7,) [rad]; None: the model's.
        limit_margin: A solution closer than this to a joint limit is not valid [rad] (the
            margin of ``PandaIK``).

    Returns:
        The configurations (n, m, 8, 7) [rad] and their validity (n, m, 8).

    Raises:
        ValueError: If a pose is not a finite rigid transform, q7 not finite values of shape
            (m,), the limits not finite (7,) arrays or the margin negative.
    """
    X = _poses(X_WG, "X_WG")
    return solve_flange(X @ X_TCP_FLANGE, q7, lower, upper, limit_margin)


def solve_tcp_paired(
    X_WG: npt.ArrayLike,
    q7: npt.ArrayLike,
    lower: npt.ArrayLike | None = None,
    upper: npt.ArrayLike | None = None,
    limit_margin: float = 0.01,
) -> AnalyticIKResult:
    """Every closed-form IK branch putting the tcp at pose ``X_WG[i]`` with joint 7 at its own
    value ``q7[i]``: :func:`solve_tcp` of the pairs, not of every pose with every value.

    Args:
        X_WG: Tcp poses in the base (world) frame, shape (n, 4, 4).
        q7: One value of joint 7 per pose [rad], shape (n,).
        lower: Lower joint limits (7,) [rad]; None: the model's.
        upper: Upper joint limits (7,) [rad]; None: the model's.
        limit_margin: A solution closer than this to a joint limit is not valid [rad].

    Returns:
        The configurations (n, 1, 8, 7) [rad] and their validity (n, 1, 8).
    """
    X = _poses(X_WG, "X_WG") @ X_TCP_FLANGE
    q7 = _q7_values(q7)
    if len(q7) != len(X):
        raise ValueError(f"Expected one q7 per pose, got {len(q7)} for {len(X)} poses")
    return _solved(X, q7[:, None], 1, lower, upper, limit_margin)


def branch_of(q: npt.ArrayLike | None, tol: float = 1e-6) -> int:
    """The branch (:class:`AnalyticIKResult`) of configuration ``q`` (7,) [rad]: the one of the
    closed form at its own tcp pose and joint 7 that reproduces it; -1 for None, or where none
    does within ``tol`` [rad] (a configuration on a branch boundary, within rounding)."""
    if q is None:
        return -1
    q = _joint_array(q)
    res = solve_tcp(tcp_fk(q), q[6], limit_margin=0.0)
    with np.errstate(invalid="ignore"):
        err = np.abs(res.q[0, 0] - q).max(axis=1)  # (8,), NaN where the branch has no solution
    err = np.where(np.isnan(err), np.inf, err)
    b = int(np.argmin(err))
    return b if err[b] <= tol else -1
