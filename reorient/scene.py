"""Scene building with ``mujoco.MjSpec``: the vendored Panda on a table, objects to reorient.

The Menagerie XML is never edited; everything on top of it is added here:

- a ``tcp`` site between the fingertips on body ``hand`` (+z along the fingers, +y closing);
- gravity compensation of the arm through its actuators (``gravcomp``, as the real robot's
  controller does), so the position servos track without sagging;
- a stronger gripper servo (the stock gain of 100 N/m squeezes a 5 cm object with about 1.25 N per
  finger, which does not hold it; 1000 N/m gives about 12 N per finger);
- a table whose top is the plane ``z = TABLE_Z`` with the robot base on it, a floor 0.75 m lower
  (a floor at the table height would duplicate every contact);
- the objects as free bodies, with the contact settings below.

Contact settings and why:

- ``cone = elliptic``, ``impratio = 10``: elliptic friction cones with a higher impedance ratio make
  sticking contacts stiffer, so a held object creeps less in the fingers.
- multi-contact CCD (on by default since MuJoCo 4; ``mjDSBL_MULTICCD`` would turn it off): several
  contact points between convex shapes (pads vs. cylinder or bottle parts) instead of one, so a
  two-pad grasp resists torques about the closing axis in the rigid mode.
- object ``condim = 4`` with torsional friction 0.01 m: resists spinning about the contact normal,
  both in the fingers and on the pivot edge.
- object ``solref = (0.005, 1)``: stiffer than the default 0.02 s; the edge creeps toward the grasp
  by a few mm during the pivot through soft-contact compliance, and the stiffer contact cuts that
  (0.005 s is still more than twice the 2 ms timestep, as MuJoCo requires for stability).
- friction: objects 1.0, pads 1.5, table 0.6.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from reorient import assets
from reorient.objects import ObjectSpec, bottle_mesh

#: Height of the table top in world [m]; the robot base stands on it at the world origin.
TABLE_Z = 0.0
#: Table top extent in world x and y [m] (min, max).
TABLE_X = (-0.35, 1.05)
TABLE_Y = (-0.75, 0.75)
TABLE_THICKNESS = 0.05
FLOOR_Z = -0.75

#: Distance from the hand frame to the point between the fingertip pads, along hand z [m].
TCP_OFFSET = 0.1034

#: The Panda's ready configuration (the Menagerie keyframe ``home``) [rad], gripper open.
HOME_Q = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])
ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
ARM_ACTUATORS = tuple(f"actuator{i}" for i in range(1, 8))
GRIPPER_ACTUATOR = "actuator8"
GRIPPER_OPEN = 255.0
GRIPPER_CLOSED = 0.0
GRIPPER_GAIN = 1000.0  # [N/m] on the finger tendon (stock: 100)

OBJECT_FRICTION = (1.0, 0.01, 0.0001)
PAD_FRICTION = (1.5, 0.01, 0.0001)
TABLE_FRICTION = (0.6, 0.005, 0.0001)
OBJECT_SOLREF = (0.005, 1.0)

OBJECT_RGBA = {
    "cuboid": (0.85, 0.35, 0.25, 1.0),
    "cylinder": (0.25, 0.55, 0.85, 1.0),
    "bottle": (0.95, 0.80, 0.10, 1.0),
}


#: Passive slippage joints of the ``slip`` variant: damping [N m s/rad] and armature [kg m^2].
#: Light damping lets the pads turn with the object without torsional friction (the study used
#: 1e-4); the armature keeps the tiny pad bodies numerically stable at the 2 ms timestep.
PAD_HINGE_DAMPING = 1e-4
PAD_HINGE_ARMATURE = 1e-5
VIRTUAL_JOINT_DAMPING = 1e-4
#: The slip joints have no limits. They would otherwise inherit the Menagerie default range of
#: +-166 deg, and the pads keep the turn of every object pivoted before: after a cuboid and a
#: cylinder they sat at +-160 deg, and the third object (the bottle) jammed them at the limit after
#: 66-72 deg of its 90 deg pivot, hung off the table and landed 45 mm from its goal.
#: Passive joints the slip variant adds (none is actuated).
SLIP_JOINTS = ("left_finger_pad_hinge", "right_finger_pad_hinge", "virtual_grasp_hinge")


def add_slippage_joints(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """Turn a Panda spec into the rotational-slippage variant, in place.

    For each finger, the five fingertip pad boxes move into a child body at their centre that
    turns on a hinge about the closing axis (the finger's y axis), so the pads can turn with the
    object instead of resisting by torsional friction. A virtual revolute joint on the same axis
    sits at the tcp: a 1 g body with a hinge about hand y, carrying a site ``virtual_grasp``; it
    has no geoms and only marks the axis the object turns about in the grasp. Planning targets the
    tcp with the hand orientation held fixed, which is what IK on this chain gives when the
    virtual joint absorbs the object's rotation. The 7 arm joints stay the only actuated ones.
    """
    for finger in ("left_finger", "right_finger"):
        body = spec.body(finger)
        pads = [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX]
        centre = np.mean([np.array(g.pos) for g in pads], axis=0)
        pad_body = body.add_body(name=f"{finger}_pad", pos=centre.tolist())
        pad_body.add_joint(
            name=f"{finger}_pad_hinge",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 1.0, 0.0],
            damping=PAD_HINGE_DAMPING,
            armature=PAD_HINGE_ARMATURE,
            limited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )
        for k, g in enumerate(pads):
            pad_body.add_geom(
                name=f"{finger}_pad_{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=list(g.size),
                pos=(np.array(g.pos) - centre).tolist(),
                friction=PAD_FRICTION,
                rgba=[0.15, 0.15, 0.15, 1.0],
                mass=0.002,
            )
        for g in pads:
            spec.delete(g)
    virtual = spec.body("hand").add_body(name="virtual_grasp", pos=[0.0, 0.0, TCP_OFFSET])
    virtual.add_joint(
        name="virtual_grasp_hinge",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0.0, 1.0, 0.0],
        damping=VIRTUAL_JOINT_DAMPING,
        armature=PAD_HINGE_ARMATURE,
        limited=mujoco.mjtLimited.mjLIMITED_FALSE,
    )
    virtual.add_site(name="virtual_grasp", size=[0.004, 0, 0], rgba=[0, 0.6, 1, 1])
    virtual.mass = 0.001
    virtual.inertia = [1e-7, 1e-7, 1e-7]
    virtual.explicitinertial = True
    return spec


def panda_spec(slip: bool = False) -> mujoco.MjSpec:
    """Load the vendored Panda as an ``MjSpec`` with the ``tcp`` site and the stronger gripper.

    Args:
        slip: Build the rotational-slippage variant (:func:`add_slippage_joints`).
    """
    spec = mujoco.MjSpec.from_file(str(assets.PANDA_XML))
    spec.modelname = "reorient_scene"
    hand = spec.body("hand")
    hand.add_site(name="tcp", pos=[0.0, 0.0, TCP_OFFSET], size=[0.005, 0, 0], rgba=[1, 0, 0, 1])
    grip = spec.actuator(GRIPPER_ACTUATOR)
    scale = GRIPPER_GAIN / 100.0
    grip.gainprm[0] = grip.gainprm[0] * scale
    grip.biasprm[1] = grip.biasprm[1] * scale
    grip.biasprm[2] = grip.biasprm[2] * scale
    for finger in ("left_finger", "right_finger"):
        for geom in spec.body(finger).geoms:
            if geom.type == mujoco.mjtGeom.mjGEOM_BOX:  # the five fingertip pads
                geom.friction = PAD_FRICTION
    # Gravity compensation, as the real Panda's controller does: without it the position servos
    # sag under the arm's weight by up to 0.01 rad (about 1 cm at the hand).
    for name in (
        "link1",
        "link2",
        "link3",
        "link4",
        "link5",
        "link6",
        "link7",
        "hand",
        "left_finger",
        "right_finger",
    ):
        spec.body(name).gravcomp = 1.0
    for name in ARM_JOINTS:
        spec.joint(name).actgravcomp = True
    for key in list(spec.keys):
        spec.delete(key)
    return add_slippage_joints(spec) if slip else spec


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


def _add_table(spec: mujoco.MjSpec) -> None:
    wb = spec.worldbody
    hx = 0.5 * (TABLE_X[1] - TABLE_X[0])
    hy = 0.5 * (TABLE_Y[1] - TABLE_Y[0])
    wb.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, 0.5 * TABLE_THICKNESS],
        pos=[0.5 * (TABLE_X[0] + TABLE_X[1]), 0.0, TABLE_Z - 0.5 * TABLE_THICKNESS],
        rgba=[0.55, 0.45, 0.35, 1.0],
        friction=TABLE_FRICTION,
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


def _add_object(spec: mujoco.MjSpec, i: int, obj: ObjectSpec, X_WO: np.ndarray) -> None:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(X_WO[:3, :3]).ravel())
    body = spec.worldbody.add_body(name=f"object_{i}", pos=X_WO[:3, 3].tolist(), quat=quat.tolist())
    body.add_freejoint(name=f"object_{i}_free")
    common = {
        "friction": OBJECT_FRICTION,
        "condim": 4,
        "solref": OBJECT_SOLREF,
        "rgba": OBJECT_RGBA[obj.kind],
    }
    if obj.kind == "cuboid":
        body.add_geom(
            name=f"object_{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=(0.5 * obj.extents).tolist(),
            mass=obj.mass,
            **common,
        )
    elif obj.kind == "cylinder":
        r, h = obj.size
        body.add_geom(
            name=f"object_{i}_geom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[r, 0.5 * h, 0.0],
            mass=obj.mass,
            **common,
        )
    else:
        parts = assets.bottle_collision_parts()
        if spec.mesh("bottle_visual") is None:
            spec.add_mesh(name="bottle_visual", file=str(assets.BOTTLE_MESH))
            for k, path in enumerate(parts):
                spec.add_mesh(name=f"bottle_part_{k}", file=str(path))
        volumes = [_mesh_volume(p) for p in parts]
        for k, vol in enumerate(volumes):
            body.add_geom(
                name=f"object_{i}_part_{k}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"bottle_part_{k}",
                mass=obj.mass * vol / sum(volumes),
                group=3,
                **{**common, "rgba": (0.9, 0.75, 0.1, 0.0)},
            )
        body.add_geom(
            name=f"object_{i}_visual",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname="bottle_visual",
            contype=0,
            conaffinity=0,
            mass=0.0,
            density=0.0,
            rgba=OBJECT_RGBA["bottle"],
        )


@cache
def _mesh_volume(path: Path) -> float:
    """Convex-hull volume of a collision part [m^3], read once per process (every scene with a
    bottle needs it to split the bottle's mass over its parts)."""
    import trimesh

    return float(trimesh.load(path, force="mesh").convex_hull.volume)


def build_scene(
    objects: Sequence[ObjectSpec],
    poses: Sequence[npt.ArrayLike],
    arm_q: npt.ArrayLike = HOME_Q,
    slip: bool = False,
) -> Scene:
    """Build and compile a scene: the Panda on the table and one free body per object.

    Args:
        objects: The objects, in order; object ``i`` becomes body ``object_{i}``.
        poses: Initial pose ``X_WO`` of each object, shape (4, 4) each. Call ``settle`` to let
            them come to rest before planning.
        arm_q: Arm configuration stored in keyframe 0 (``initial``) [rad], shape (7,).
        slip: Use the rotational-slippage variant of the Panda (finger-pad hinges).

    Returns:
        The compiled scene; ``scene.make_data()`` gives an ``MjData`` at keyframe ``initial``.
    """
    if len(objects) != len(poses):
        raise ValueError(f"got {len(objects)} objects but {len(poses)} poses")
    spec = panda_spec(slip=slip)
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.stat.center = [0.45, 0.0, 0.2]
    spec.stat.extent = 1.0
    _add_table(spec)
    Xs = [np.asarray(X, dtype=float) for X in poses]
    for i, (obj, X) in enumerate(zip(objects, Xs, strict=True)):
        if X.shape != (4, 4):
            raise ValueError(f"pose {i} must have shape (4, 4), got {X.shape}")
        _add_object(spec, i, obj, X)
    model = spec.compile()
    qpos = model.qpos0.copy()
    ctrl = np.zeros(model.nu)
    q_arm = np.asarray(arm_q, dtype=float)
    for name, value in zip(ARM_JOINTS, q_arm, strict=True):
        qpos[model.joint(name).qposadr[0]] = value
    for name in ("finger_joint1", "finger_joint2"):
        qpos[model.joint(name).qposadr[0]] = 0.04
    ctrl[:7] = q_arm
    ctrl[7] = GRIPPER_OPEN
    spec.add_key(name="initial", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    model = spec.compile()
    return Scene(model=model, objects=tuple(objects))


def settle(
    scene: Scene,
    data: mujoco.MjData,
    max_time: float = 3.0,
    min_time: float = 0.3,
    lin_tol: float = 0.002,
    ang_tol: float = 0.02,
) -> float:
    """Step the scene, arm held by its servos, until every object is at rest.

    Args:
        scene: The scene.
        data: Its data; modified in place.
        max_time: Give up after this much simulated time [s].
        min_time: Always simulate at least this long [s].
        lin_tol: Rest threshold on each object's speed [m/s].
        ang_tol: Rest threshold on each object's angular speed [rad/s].

    Returns:
        The simulated time [s].
    """
    m = scene.model
    data.ctrl[scene.arm_actuator_ids] = data.qpos[scene.arm_qpos_adr]
    t0 = data.time
    while data.time - t0 < max_time:
        mujoco.mj_step(m, data)
        if data.time - t0 < min_time:
            continue
        speeds = [scene.object_velocity(data, i) for i in range(len(scene.objects))]
        if all(np.linalg.norm(v) < lin_tol and np.linalg.norm(w) < ang_tol for v, w in speeds):
            break
    return float(data.time - t0)


def resting_pose_on_table(obj: ObjectSpec, R_WO: npt.ArrayLike, xy: npt.ArrayLike) -> np.ndarray:
    """Pose ``X_WO`` with orientation ``R_WO`` whose lowest point touches the table at ``xy``."""
    R = np.asarray(R_WO, dtype=float)
    if obj.kind == "bottle":
        pts = np.asarray(bottle_mesh().vertices) @ R.T
        lowest = pts[:, 2].min()
    elif obj.kind == "cylinder":
        r, h = obj.size
        a = R[:, 2]
        # Lowest point of a cylinder: half height along the axis plus the rim radius.
        lowest = -(0.5 * h * abs(a[2]) + r * np.sqrt(max(0.0, 1.0 - a[2] ** 2)))
    else:
        half = 0.5 * obj.extents
        lowest = -float(np.abs(R[2, :]) @ half)
    X = np.eye(4)
    X[:3, :3] = R
    X[:2, 3] = np.asarray(xy, dtype=float)[:2]
    X[2, 3] = TABLE_Z - lowest
    return X
