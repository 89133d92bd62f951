"""Scene building with ``mujoco.MjSpec``: the Panda (:mod:`reorient.sim.panda`) on a table,
and the objects to reorient.

- a table all around the robot, whose top is the plane ``z = TABLE_Z`` with the robot base on it
  at the world origin (``TABLE_X`` x ``TABLE_Y``), a floor 0.75 m lower (a floor at the table
  height would duplicate every contact);
- the objects as free bodies, with the contact settings below.

Contact settings and why:

- ``cone = elliptic``, ``impratio = 10``: elliptic friction cones with a higher impedance ratio make
  sticking contacts stiffer, so a held object creeps less in the fingers.
- multi-contact CCD (on by default since MuJoCo 4; ``mjDSBL_MULTICCD`` would turn it off): several
  contact points between convex shapes (pads vs. cylinder or bottle parts) instead of one, so a
  two-pad grasp resists torques about the closing axis in the rigid mode.
- object ``condim = 4`` with torsional friction 0.01 m: resists spinning about the contact normal,
  both in the fingers and on the pivot edge.
- object ``solref = (0.005, 1)``: stiffer than the default 0.02 s, so the pivot edge creeps less
  toward the grasp through soft-contact compliance (0.005 s is still more than twice the 2 ms
  timestep, as MuJoCo requires for stability).
- friction in effect: object-table 0.6 (``TABLE_FRICTION``), object-pad 1.5 (``PAD_FRICTION``),
  object-object 1.0 (``OBJECT_FRICTION``). MuJoCo takes the element-wise larger friction of two
  geoms of equal ``priority``, and all contact parameters of the geom with the higher priority;
  the table has priority 2 (with the objects' condim and solref), so its own friction is the
  friction under every object, and the pads priority 1 (:mod:`reorient.sim.physics`), so theirs
  is the friction between pads and objects, also when randomised below the objects'.
  ``tests/test_scene.py`` reads the friction of real contacts back from ``MjData.contact``.

What was seen with the defaults: docs/history.md, Contact settings.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt
import trimesh

from reorient.geometry.objects import ObjectSpec
from reorient.sim.cameras import add_cameras
from reorient.sim.panda import (
    ARM_ACTUATORS,
    ARM_JOINTS,
    FINGER_JOINTS,
    FINGER_OPEN,
    GRIPPER_ACTUATOR,
    GRIPPER_OPEN,
    HOME_Q,
    panda_spec,
)
from reorient.sim.physics import (
    OBJECT_FRICTION,
    OBJECT_SOLREF,
    TABLE_FRICTION,
    TABLE_PRIORITY,
    Physics,
    apply_robot_physics,
)

#: Height of the table top in world [m]; the robot base stands on it at the world origin.
TABLE_Z = 0.0
#: Table top extent in world x and y [m] (min, max): all around the robot base, past the
#: sampled workspace (object centres up to 0.70 m from the base, objects up to 0.26 m long).
TABLE_X = (-0.95, 0.95)
TABLE_Y = (-0.95, 0.95)
TABLE_THICKNESS = 0.05
#: The robot base's footprint on the table in world x and y [m] (link0's collision mesh, 5 mm
#: around it): no object may stand there.
BASE_FOOTPRINT_X = (-0.16, 0.08)
BASE_FOOTPRINT_Y = (-0.10, 0.10)
FLOOR_Z = -0.75


@dataclass
class Scene:
    """A compiled scene and the bookkeeping to read and write its objects.

    Attributes:
        model: The compiled MuJoCo model.
        objects: The object specs, in scene order; object ``i`` is body ``object_{i}``.
        table_z: Height of the table top [m].
    """

    model: mujoco.MjModel
    objects: tuple[ObjectSpec, ...]
    table_z: float = TABLE_Z
    body_ids: tuple[int, ...] = field(init=False)
    qpos_adr: tuple[int, ...] = field(init=False)
    qvel_adr: tuple[int, ...] = field(init=False)
    arm_qpos_adr: np.ndarray = field(init=False)
    arm_dof_adr: np.ndarray = field(init=False)
    arm_actuator_ids: np.ndarray = field(init=False)
    gripper_actuator_id: int = field(init=False)
    tcp_site_id: int = field(init=False)

    def __post_init__(self) -> None:
        m = self.model
        names = [f"object_{i}" for i in range(len(self.objects))]
        self.body_ids = tuple(m.body(n).id for n in names)
        jnt = [m.body_jntadr[b] for b in self.body_ids]
        self.qpos_adr = tuple(int(m.jnt_qposadr[j]) for j in jnt)
        self.qvel_adr = tuple(int(m.jnt_dofadr[j]) for j in jnt)
        arm = [m.joint(n) for n in ARM_JOINTS]
        self.arm_qpos_adr = np.array([int(j.qposadr[0]) for j in arm])
        self.arm_dof_adr = np.array([int(j.dofadr[0]) for j in arm])
        self.arm_actuator_ids = np.array([m.actuator(n).id for n in ARM_ACTUATORS])
        self.gripper_actuator_id = m.actuator(GRIPPER_ACTUATOR).id
        self.tcp_site_id = m.site("tcp").id

    def make_data(self) -> mujoco.MjData:
        """A fresh ``MjData`` at the keyframe ``initial`` (objects at their given poses)."""
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, 0)
        mujoco.mj_forward(self.model, data)
        return data

    def object_pose(self, data: mujoco.MjData, i: int) -> np.ndarray:
        """Pose ``X_WO`` of object ``i``, shape (4, 4)."""
        X = np.eye(4)
        X[:3, :3] = data.xmat[self.body_ids[i]].reshape(3, 3)
        X[:3, 3] = data.xpos[self.body_ids[i]]
        return X

    def set_object_pose(self, data: mujoco.MjData, i: int, X_WO: npt.ArrayLike) -> None:
        """Teleport object ``i`` to ``X_WO`` at rest (call ``mj_forward`` afterwards)."""
        X = np.asarray(X_WO, dtype=float)
        a = self.qpos_adr[i]
        data.qpos[a : a + 3] = X[:3, 3]
        mujoco.mju_mat2Quat(data.qpos[a + 3 : a + 7], X[:3, :3].ravel())
        data.qvel[self.qvel_adr[i] : self.qvel_adr[i] + 6] = 0.0

    def object_velocity(self, data: mujoco.MjData, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Linear velocity in world [m/s] and angular velocity in the object frame [rad/s] of object
        ``i``, each shape (3,) (MuJoCo's free-joint convention)."""
        a = self.qvel_adr[i]
        return data.qvel[a : a + 3].copy(), data.qvel[a + 3 : a + 6].copy()

    def arm_q(self, data: mujoco.MjData) -> np.ndarray:
        """The 7 arm joint positions [rad]."""
        return data.qpos[self.arm_qpos_adr].copy()

    def tcp_pose(self, data: mujoco.MjData) -> np.ndarray:
        """Pose ``X_WG`` of the ``tcp`` site, shape (4, 4)."""
        X = np.eye(4)
        X[:3, :3] = data.site_xmat[self.tcp_site_id].reshape(3, 3)
        X[:3, 3] = data.site_xpos[self.tcp_site_id]
        return X


def _add_table(spec: mujoco.MjSpec, physics: Physics) -> None:
    wb = spec.worldbody
    hx = 0.5 * (TABLE_X[1] - TABLE_X[0])
    hy = 0.5 * (TABLE_Y[1] - TABLE_Y[0])
    wb.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, 0.5 * TABLE_THICKNESS],
        pos=[0.5 * (TABLE_X[0] + TABLE_X[1]), 0.0, TABLE_Z - 0.5 * TABLE_THICKNESS],
        rgba=[0.55, 0.45, 0.35, 1.0],
        friction=(physics.table_friction, *TABLE_FRICTION[1:]),
        # Its contact parameters win over the objects' (see the module docstring): its own
        # friction, with the objects' condim and stiff solref.
        priority=TABLE_PRIORITY,
        condim=4,
        solref=OBJECT_SOLREF,
    )
    wb.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.05],
        pos=[0.0, 0.0, FLOOR_Z],
        rgba=[0.3, 0.35, 0.4, 1.0],
    )
    wb.add_light(
        name="key",
        pos=[0.5, -0.5, 2.0],
        dir=[0.0, 0.3, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
    )


def _add_object(
    spec: mujoco.MjSpec, i: int, obj: ObjectSpec, X_WO: np.ndarray, physics: Physics
) -> None:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(X_WO[:3, :3]).ravel())
    body = spec.worldbody.add_body(name=f"object_{i}", pos=X_WO[:3, 3].tolist(), quat=quat.tolist())
    body.add_freejoint(name=f"object_{i}_free")
    common = {
        "friction": (physics.object_friction, *OBJECT_FRICTION[1:]),
        "condim": 4,
        "solref": OBJECT_SOLREF,
        "rgba": obj.info.rgba,
    }
    mass = obj.mass * physics.mass_scale
    if obj.shape == "box":
        body.add_geom(
            name=f"object_{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=(0.5 * obj.extents).tolist(),
            mass=mass,
            **common,
        )
    elif obj.shape == "cylinder":
        r, h = obj.size
        body.add_geom(
            name=f"object_{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[r, 0.5 * h, 0.0],
            mass=mass,
            **common,
        )
    else:  # a scan: convex collision parts, and the visual mesh (no contacts)
        visual, parts = obj.info.mesh, list(obj.info.collision_parts)
        if not parts:
            raise FileNotFoundError(
                f"no collision parts for {obj.kind}; run scripts/prepare_bottle.py or "
                "scripts/prepare_ycb.py"
            )
        if spec.mesh(f"{obj.kind}_visual") is None:
            spec.add_mesh(name=f"{obj.kind}_visual", file=str(visual))
            for k, path in enumerate(parts):
                spec.add_mesh(name=f"{obj.kind}_part_{k}", file=str(path))
        volumes = [_mesh_volume(p) for p in parts]
        rgba = obj.info.rgba
        for k, vol in enumerate(volumes):
            body.add_geom(
                name=f"object_{i}_part_{k}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"{obj.kind}_part_{k}",
                mass=mass * vol / sum(volumes),
                group=3,
                **{**common, "rgba": (0.9, 0.75, 0.1, 0.0)},  # group 3: not drawn
            )
        body.add_geom(
            name=f"object_{i}_visual",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"{obj.kind}_visual",
            contype=0,
            conaffinity=0,
            mass=0.0,
            density=0.0,
            rgba=rgba,
        )


@cache
def _mesh_volume(path: Path) -> float:
    """Convex-hull volume of a collision part [m^3], read once per process (every scene with a
    bottle needs it to split the bottle's mass over its parts)."""
    return float(trimesh.load_mesh(path).convex_hull.volume)


@cache
def _robot_nq(slip: bool) -> int:
    """Number of position coordinates of the robot alone (the slip variant has its hinges)."""
    return int(panda_spec(slip=slip).compile().nq)


def build_scene(
    objects: Sequence[ObjectSpec],
    poses: Sequence[npt.ArrayLike],
    arm_q: npt.ArrayLike = HOME_Q,
    slip: bool = False,
    physics: Physics | None = None,
) -> Scene:
    """Build and compile a scene: the Panda on the table and one free body per object.

    Args:
        objects: The objects, in order; object ``i`` becomes body ``object_{i}``.
        poses: Initial pose ``X_WO`` of each object, shape (4, 4) each. Call ``settle`` to let
            them come to rest before planning.
        arm_q: Arm configuration stored in keyframe 0 (``initial``) [rad], shape (7,).
        slip: Use the rotational-slippage variant of the Panda (finger-pad hinges).
        physics: Friction, masses, joint and servo parameters and the timestep
            (:class:`reorient.sim.physics.Physics`; None: the nominal ``Physics()``). Its
            ``size_scale`` and pose noise act elsewhere (sampling, the planner's input).

    Returns:
        The compiled scene; ``scene.make_data()`` gives an ``MjData`` at keyframe ``initial``.
    """
    if len(objects) != len(poses):
        raise ValueError(f"got {len(objects)} objects but {len(poses)} poses")
    physics = physics or Physics()
    spec = panda_spec(slip=slip)
    apply_robot_physics(spec, physics)
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.stat.center = [0.45, 0.0, 0.2]
    spec.stat.extent = 1.0
    _add_table(spec, physics)
    add_cameras(spec, TABLE_Z)
    Xs = [np.asarray(X, dtype=float) for X in poses]
    for i, (obj, X) in enumerate(zip(objects, Xs, strict=True)):
        if X.shape != (4, 4):
            raise ValueError(f"pose {i} must have shape (4, 4), got {X.shape}")
        _add_object(spec, i, obj, X, physics)
    # One compile: the keyframe is added as a placeholder of the right size (the robot's joints,
    # then a free joint of 7 numbers per object) and filled in on the compiled model from its own
    # qpos0, which holds the objects' poses as the compiler wrote them.
    spec.add_key(name="initial", qpos=[0.0] * (_robot_nq(slip) + 7 * len(objects)))
    model = spec.compile()
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    q_arm = np.asarray(arm_q, dtype=float)
    for name, value in zip(ARM_JOINTS, q_arm, strict=True):
        qpos[model.joint(name).qposadr[0]] = value
    for name in FINGER_JOINTS:
        qpos[model.joint(name).qposadr[0]] = FINGER_OPEN
    ctrl[:7] = q_arm
    ctrl[7] = GRIPPER_OPEN
    key = model.key("initial")
    key.qpos[:], key.ctrl[:] = qpos, ctrl
    return Scene(model=model, objects=tuple(objects))
