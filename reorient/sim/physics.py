"""The physical parameters a scene is built with, and the noise on the pose the planner is given.

:class:`Physics` holds one value per randomisation factor (:data:`FACTORS`, the names used in
randomisation specs, on the command line and as ``rand_<factor>`` keys of ``trials.jsonl``). Its
defaults are the nominal scene of :mod:`reorient.sim.scene` and :mod:`reorient.sim.panda`, so a
scene built with ``Physics()`` is the scene built without one. What each factor changes:

- ``table_friction``, ``object_friction``, ``pad_friction``: the sliding friction coefficient of
  the table top, of the objects and of the fingertip pads (torsional and rolling unchanged).
  Contact priorities decide which one a contact has: the table's under every object (priority
  ``TABLE_PRIORITY``), the pads' between pads and an object (``PAD_PRIORITY``), so
  ``object_friction`` acts between two objects only;
- ``mass_scale``: every object's mass (inertia follows, the shape is kept);
- ``size_scale``: the dimensions of random cuboids and cylinders, drawn from the sampler's ranges
  and then scaled (:func:`reorient.sim.sampling.sample_scene`). The bottle is a fixed YCB scan
  and keeps its size; objects of a scene file keep theirs;
- ``hinge_damping``, ``hinge_frictionloss``: damping [N m s/rad] and dry friction [N m] of the
  slip variant's finger-pad hinges and virtual grasp joint (the rigid variant has none);
- ``actuator_gain_scale``: the stiffness (``kp``) of the seven arm position servos, their
  damping kept;
- ``gripper_force_scale``: the gripper servo's gain, bias and force limit, so its squeeze scales;
- ``pose_noise_m``, ``yaw_noise_deg``: standard deviations of Gaussian noise on the object pose
  the planner reads (horizontal position, yaw about the vertical through the object's origin).
  The simulated object does not move; the plan and its goal carry the error, so the position
  error of a trial includes it;
- ``timestep``: the physics timestep [s] (at most 2.5 ms: the objects' contact ``solref`` of
  5 ms must stay at least twice the timestep).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from reorient.sim.panda import (
    ARM_ACTUATORS,
    GRIPPER_ACTUATOR,
    PAD_FRICTION,
    PAD_HINGE_DAMPING,
    SLIP_JOINTS,
    pad_geoms,
)

#: Sliding, torsional and rolling friction of the objects and of the table top.
OBJECT_FRICTION = (1.0, 0.01, 0.0001)
TABLE_FRICTION = (0.6, 0.005, 0.0001)
OBJECT_SOLREF = (0.005, 1.0)
#: The physics timestep of the nominal scene [s] (MuJoCo's default, kept by the Menagerie model).
TIMESTEP = 0.002
#: Contact priorities: the table's parameters win under everything, the pads' over the objects'.
TABLE_PRIORITY, PAD_PRIORITY = 2, 1
#: The pads' contact settings. With a higher priority than the objects, a pad-object contact takes
#: the pad's friction (``pad_friction`` acts also below the objects' friction, which the
#: element-wise maximum of equal priorities would hide), condim and solref; these are the values
#: such a contact had when pads and objects shared a priority: the objects' condim 4, and the
#: average of MuJoCo's default solref (0.02 s) and the objects' (0.005 s).
PAD_CONDIM = 4
PAD_SOLREF = (0.5 * (0.02 + OBJECT_SOLREF[0]), 1.0)


@dataclass(frozen=True)
class Physics:
    """One value per randomisation factor; the defaults are the nominal scene."""

    table_friction: float = TABLE_FRICTION[0]
    object_friction: float = OBJECT_FRICTION[0]
    pad_friction: float = PAD_FRICTION[0]
    mass_scale: float = 1.0
    size_scale: float = 1.0
    hinge_damping: float = PAD_HINGE_DAMPING
    hinge_frictionloss: float = 0.0
    actuator_gain_scale: float = 1.0
    gripper_force_scale: float = 1.0
    pose_noise_m: float = 0.0
    yaw_noise_deg: float = 0.0
    timestep: float = TIMESTEP

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not in_range(name, value):
                raise ValueError(f"{name} = {value} is out of its range {range_text(name)}")

    def as_row(self) -> dict[str, float]:
        """The ``rand_<factor>`` keys of a ``trials.jsonl`` row."""
        return {f"rand_{k}": float(v) for k, v in asdict(self).items()}

    @property
    def has_pose_noise(self) -> bool:
        """Whether the planner is given noisy object poses."""
        return self.pose_noise_m > 0.0 or self.yaw_noise_deg > 0.0


#: The factors, in the order of :class:`Physics` (the contract: specs, CLI and rows use these).
FACTORS: tuple[str, ...] = tuple(f.name for f in fields(Physics))
#: Each factor's unit, for tables and plot labels.
FACTOR_UNITS: dict[str, str] = {
    "table_friction": "",
    "object_friction": "",
    "pad_friction": "",
    "mass_scale": "x",
    "size_scale": "x",
    "hinge_damping": "N m s/rad",
    "hinge_frictionloss": "N m",
    "actuator_gain_scale": "x",
    "gripper_force_scale": "x",
    "pose_noise_m": "m",
    "yaw_noise_deg": "deg",
    "timestep": "s",
}
#: Valid values per factor: ``(low, high, low_included)``.
FACTOR_RANGES: dict[str, tuple[float, float, bool]] = {
    "table_friction": (0.0, 10.0, False),
    "object_friction": (0.0, 10.0, False),
    "pad_friction": (0.0, 10.0, False),
    "mass_scale": (0.0, 100.0, False),
    "size_scale": (0.0, 3.0, False),
    "hinge_damping": (0.0, 10.0, True),
    "hinge_frictionloss": (0.0, 10.0, True),
    "actuator_gain_scale": (0.0, 100.0, False),
    "gripper_force_scale": (0.0, 100.0, False),
    "pose_noise_m": (0.0, 0.1, True),
    "yaw_noise_deg": (0.0, 45.0, True),
    "timestep": (0.0, 0.5 * OBJECT_SOLREF[0], False),
}


def in_range(name: str, value: float) -> bool:
    """Whether ``value`` is a valid (finite) value of factor ``name``."""
    lo, hi, closed = FACTOR_RANGES[name]
    return math.isfinite(value) and (lo <= value if closed else lo < value) and value <= hi


def range_text(name: str) -> str:
    """A factor's valid range as an interval, e.g. ``(0, 10]``."""
    lo, hi, closed = FACTOR_RANGES[name]
    return f"{'[' if closed else '('}{lo:g}, {hi:g}]"


def apply_robot_physics(spec: mujoco.MjSpec, physics: Physics) -> None:
    """Set the robot's factors and the timestep on a Panda spec (either variant), in place."""
    for geom in pad_geoms(spec):
        geom.friction = (physics.pad_friction, *PAD_FRICTION[1:])
        geom.priority = PAD_PRIORITY
        geom.condim = PAD_CONDIM
        geom.solref = PAD_SOLREF
    for name in SLIP_JOINTS:
        joint = spec.joint(name)
        if joint is not None:  # the slip variant's passive joints
            joint.damping = [physics.hinge_damping, *joint.damping[1:]]
            joint.frictionloss = physics.hinge_frictionloss
    for name in ARM_ACTUATORS:  # kp in gainprm[0] and -kp in biasprm[1]; kv (biasprm[2]) kept
        act = spec.actuator(name)
        act.gainprm[0] = act.gainprm[0] * physics.actuator_gain_scale
        act.biasprm[1] = act.biasprm[1] * physics.actuator_gain_scale
    grip, s = spec.actuator(GRIPPER_ACTUATOR), physics.gripper_force_scale
    grip.gainprm[0] = grip.gainprm[0] * s
    grip.biasprm[1] = grip.biasprm[1] * s
    grip.biasprm[2] = grip.biasprm[2] * s
    grip.forcerange = [grip.forcerange[0] * s, grip.forcerange[1] * s]
    spec.option.timestep = physics.timestep


class PoseNoise:
    """Gaussian noise on the object poses given to the planner, drawn from its own generator.

    Args:
        physics: Its ``pose_noise_m`` (standard deviation of the x and y offsets [m]) and
            ``yaw_noise_deg`` (of the turn about the vertical through the origin [deg]).
        rng: The generator; one draw of three normals per pose.
    """

    def __init__(self, physics: Physics, rng: np.random.Generator) -> None:
        self.sigma_m = physics.pose_noise_m
        self.sigma_deg = physics.yaw_noise_deg
        self.rng = rng

    def __call__(self, X_WO: np.ndarray) -> np.ndarray:
        """A noisy copy of ``X_WO``, shape (4, 4)."""
        dx, dy, dyaw = self.rng.normal(size=3) * [self.sigma_m, self.sigma_m, self.sigma_deg]
        X = np.array(X_WO, dtype=float)
        X[:3, :3] = Rotation.from_euler("z", dyaw, degrees=True).as_matrix() @ X[:3, :3]
        X[:2, 3] += (dx, dy)
        return X
