"""The Franka Panda's published motion limits, and a validator of a joint trajectory against them.

A real Panda's controller (the Franka Control Interface, FCI) takes commands at 1 kHz and rejects a
command stream that breaks its joint position, velocity, acceleration or jerk limits, its joint
torque limits (and, for a stream of torque commands, their rate), or the limits on the Cartesian
motion of the flange (translation and rotation: velocity, acceleration, jerk). The values below
are those of the Panda's "Robot and interface specifications" in the FCI documentation, as
libfranka's ``rate_limiting.h`` also states them (Franka Emika, libfranka 0.x, for the Panda,
not the FR3).

:func:`validate` checks a trajectory sampled at the command rate (``COMMAND_DT``, 1 ms) the way
the controller sees it: velocities, accelerations and jerks as backward differences of the
commanded positions; joint torques by MuJoCo's inverse dynamics (``mj_inverse``) of the arm model
at each sample (gravity, Coriolis and inertia; with ``extra_torque`` the joint torques of the
contact forces a rollout measured); the flange's pose by the closed-form forward kinematics. It
reports each limit's worst ratio (1 is the limit) and the worst of all, e.g.
``"jerk joint 6: 0.83"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicHermiteSpline

from reorient.planning.analytic_ik import flange_fk

#: The controller's command period [s] (1 kHz).
COMMAND_DT = 0.001
#: Joint position limits [rad].
PANDA_POSITION_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
PANDA_POSITION_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
#: Joint velocity limits [rad/s].
PANDA_VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
#: Joint acceleration limits [rad/s^2].
PANDA_ACCELERATION_LIMITS = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
#: Joint jerk limits [rad/s^3].
PANDA_JERK_LIMITS = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
#: Joint torque limits [N m].
PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
#: Joint torque-rate limits [N m/s].
PANDA_TORQUE_RATE_LIMITS = np.full(7, 1000.0)
#: Flange translation: velocity [m/s], acceleration [m/s^2], jerk [m/s^3].
CARTESIAN_TRANSLATION_LIMITS = (1.7, 13.0, 6500.0)
#: Flange rotation: velocity [rad/s], acceleration [rad/s^2], jerk [rad/s^3].
CARTESIAN_ROTATION_LIMITS = (2.5, 25.0, 12500.0)
#: The limits :func:`validate` checks, by name (per joint ones first).
LIMIT_NAMES = (
    "position", "velocity", "acceleration", "jerk", "torque", "torque rate",
    "translation velocity", "translation acceleration", "translation jerk",
    "rotation velocity", "rotation acceleration", "rotation jerk",
)  # fmt: skip


@dataclass(frozen=True)
class LimitReport:
    """How close a trajectory comes to each limit.

    Attributes:
        ratios: Per limit (``LIMIT_NAMES``), the largest ratio of a value to its limit over the
            trajectory (and the joints); 1 is at the limit. A position's ratio is how far into its
            range from the middle (1: at an end).
        where: Per limit, where that ratio is reached, e.g. ``"joint 6 at 1.234 s"``.
        joints: Per joint-space limit, the joint (1-7) that reaches it.
    """

    ratios: dict[str, float]
    where: dict[str, str] = field(default_factory=dict)
    joints: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Whether every limit holds (every ratio at most 1)."""
        return all(r <= 1.0 for r in self.ratios.values())

    @property
    def worst(self) -> str:
        """The limit nearest to (or furthest past) its bound, e.g. ``"jerk joint 6: 0.83"``."""
        name = max(self.ratios, key=lambda k: self.ratios[k])
        joint = f" joint {self.joints[name]}" if name in self.joints else ""
        return f"{name}{joint}: {self.ratios[name]:.2f}"


def resample(t: npt.ArrayLike, q: npt.ArrayLike, qd: npt.ArrayLike, dt: float = COMMAND_DT):
    """A trajectory's positions at the command rate: the cubic Hermite curve through its samples
    ``(t, q, qd)`` (e.g. a :class:`reorient.planning.motion.JointTrajectory`), at ``dt`` from its
    start to its end; returns (n, 7) positions [rad]."""
    t = np.asarray(t, dtype=float)
    spline = CubicHermiteSpline(t, np.asarray(q, dtype=float), np.asarray(qd, dtype=float))
    return spline(np.arange(t[0], t[-1] + 0.5 * dt, dt))


def _differences(x: np.ndarray, dt: float, order: int) -> list[np.ndarray]:
    """Backward differences of ``x`` (n, k) of orders 1..``order``, each (n, k); the first
    samples, before a difference is defined, start from rest."""
    out, d = [], x
    for _ in range(order):
        d = np.diff(d, axis=0, prepend=d[:1]) / dt
        out.append(d)
    return out


def _rotation_rates(X: np.ndarray, dt: float) -> np.ndarray:
    """Angular velocities (n, 3) [rad/s] of the frames ``X`` (n, 4, 4) sampled ``dt`` apart:
    the rotation from each frame to the next, as a rotation vector, over ``dt``."""
    R = X[:, :3, :3]
    dR = np.einsum("nji,njk->nik", R[:-1], R[1:])  # R_k^T R_{k+1}, body frame
    cos = np.clip(0.5 * (np.trace(dR, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.stack(
        [dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0], dR[:, 1, 0] - dR[:, 0, 1]], axis=1
    )
    s = np.sin(angle)
    scale = np.where(s > 1e-12, angle / (2.0 * np.where(s > 1e-12, s, 1.0)), 0.5)
    w_body = axis * scale[:, None] / dt
    w = np.einsum("nij,nj->ni", R[:-1], w_body)  # in the world frame
    return np.concatenate([np.zeros((1, 3)), w])


def validate(
    q: npt.ArrayLike,
    model: mujoco.MjModel | None = None,
    arm_dofs: npt.ArrayLike | None = None,
    dt: float = COMMAND_DT,
    extra_torque: npt.ArrayLike | None = None,
    torque_commands: bool = False,
    torque_every: int = 1,
) -> LimitReport:
    """Check joint positions ``q`` (n, 7) [rad] commanded every ``dt`` [s] against every limit.

    Args:
        q: The command stream, starting and ending at rest as a motion does (the differences
            before the first sample take it at rest).
        model: The scene's MuJoCo model, for the joint torques (inverse dynamics of the arm at
            each sample, the rest of the model at its reference pose); None skips the torques.
        arm_dofs: The arm joints' degrees of freedom in ``model`` (7,); by default 0-6.
        dt: The command period [s].
        extra_torque: Joint torques the inverse dynamics does not know of (n, 7) [N m], e.g. a
            held object's contact forces mapped through the Jacobian; added to the torques.
        torque_commands: Whether the stream is to be sent as joint torques (the torque
            interface), whose rate the controller also limits (``torque rate``); a joint
            position or velocity stream (the default) is checked for its torques, not their rate
            (the robot's own joint controller makes them).
        torque_every: Compute the torques at every k-th sample only (the inverse dynamics is
            the check's cost; the torques change smoothly between samples). Not with
            ``torque_commands``, whose rate needs every sample.

    Returns:
        The worst ratio of each limit and where it is reached.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    if q.ndim != 2 or q.shape[1] != 7 or len(q) < 2:
        raise ValueError(f"expected joint positions of shape (n >= 2, 7), got {q.shape}")
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    times = np.arange(len(q)) * dt
    ratios: dict[str, float] = {}
    where: dict[str, str] = {}
    joints: dict[str, int] = {}

    def record(name: str, ratio: np.ndarray) -> None:  # ratio (n, k)
        k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        ratios[name] = float(ratio[k])
        if ratio.shape[1] == 7:
            joints[name] = int(k[1]) + 1
        joint = f"joint {joints[name]} at " if name in joints else "at "
        where[name] = f"{joint}{times[k[0]]:.3f} s"

    mid = 0.5 * (PANDA_POSITION_MAX + PANDA_POSITION_MIN)
    half = 0.5 * (PANDA_POSITION_MAX - PANDA_POSITION_MIN)
    record("position", np.abs(q - mid) / half)
    v, a, j = _differences(q, dt, 3)
    record("velocity", np.abs(v) / PANDA_VELOCITY_LIMITS)
    record("acceleration", np.abs(a) / PANDA_ACCELERATION_LIMITS)
    record("jerk", np.abs(j) / PANDA_JERK_LIMITS)
    if model is not None:
        k = 1 if torque_commands else max(1, int(torque_every))
        tau = joint_torques(model, q[::k], v[::k], a[::k], arm_dofs)
        if extra_torque is not None:
            tau = tau + np.asarray(extra_torque, dtype=float)[::k]
        record("torque", np.repeat(np.abs(tau) / PANDA_TORQUE_LIMITS, k, axis=0)[: len(q)])
        if torque_commands:
            (dtau,) = _differences(tau, dt, 1)
            dtau[0] = 0.0  # the torque held before the first command is the first one's
            record("torque rate", np.abs(dtau) / PANDA_TORQUE_RATE_LIMITS)
    X = flange_fk(q)
    for kind, series, limits in (
        ("translation", X[:, :3, 3], CARTESIAN_TRANSLATION_LIMITS),
        ("rotation", None, CARTESIAN_ROTATION_LIMITS),
    ):
        first = _differences(series, dt, 1)[0] if series is not None else _rotation_rates(X, dt)
        rates = [first, *_differences(first, dt, 2)]
        for what, rate, limit in zip(
            ("velocity", "acceleration", "jerk"), rates, limits, strict=True
        ):
            record(f"{kind} {what}", np.linalg.norm(rate, axis=1, keepdims=True) / limit)
    return LimitReport(ratios, where, joints)


#: Scratch data for the inverse dynamics, per model (a few scenes' models at most are alive in
#: a process at once; building an ``MjData`` costs more than a motion's torques).
_SCRATCH: dict[int, tuple[mujoco.MjModel, mujoco.MjData]] = {}


def _scratch(model: mujoco.MjModel) -> mujoco.MjData:
    entry = _SCRATCH.get(id(model))
    if entry is None or entry[0] is not model:
        if len(_SCRATCH) >= 4:
            _SCRATCH.pop(next(iter(_SCRATCH)))
        entry = _SCRATCH[id(model)] = (model, mujoco.MjData(model))
    return entry[1]


def joint_torques(
    model: mujoco.MjModel,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    arm_dofs: npt.ArrayLike | None = None,
) -> np.ndarray:
    """The arm's joint torques (n, 7) [N m] that realise ``q, qd, qdd`` (n, 7): MuJoCo's inverse
    dynamics (``mj_inverse``) of ``model`` with its contacts switched off for the call (their
    forces come in as ``validate``'s ``extra_torque``), the other degrees of freedom at their
    reference pose and at rest (the fingers, the objects). Passive forces (joint damping)
    and the joints' armature are included as the model has them."""
    dofs = np.arange(7) if arm_dofs is None else np.asarray(arm_dofs, dtype=int)
    data = _scratch(model)
    data.qpos[:] = model.qpos0
    qpos_adr = model.jnt_qposadr[model.dof_jntid[dofs]]
    out = np.empty_like(q)
    flags = model.opt.disableflags
    model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONTACT  # restored below
    try:
        for k in range(len(q)):
            data.qpos[qpos_adr] = q[k]
            data.qvel[:] = 0.0
            data.qacc[:] = 0.0
            data.qvel[dofs] = qd[k]
            data.qacc[dofs] = qdd[k]
            mujoco.mj_inverse(model, data)
            out[k] = data.qfrc_inverse[dofs]
    finally:
        model.opt.disableflags = flags
    return out
