"""The vendored Franka Panda as an ``MjSpec``, and the variants built on it.

The Menagerie XML is never edited; everything on top of it is added here:

- a ``tcp`` site between the fingertips on body ``hand`` (+z along the fingers, +y closing);
- gravity compensation of the arm through its actuators (``gravcomp``, as the real robot's
  controller does), so the position servos track without sagging;
- a stronger gripper servo (``GRIPPER_GAIN``, ten times the stock 100 N/m), since the stock gain
  squeezes too weakly to hold the objects (see docs/history.md, Gripper gain);
- for the rotational-slippage grasp model, hinges at the finger pads and a virtual revolute joint
  between the fingers (:func:`add_slippage_joints`).

Names and dimensions of the robot used elsewhere are defined here once (joint, actuator and
finger names, the finger opening). Joint limits are read from the compiled model
(:func:`arm_joint_limits`), never typed in.
"""

from __future__ import annotations

from functools import cache

import mujoco
import numpy as np

from reorient import assets
from reorient.geometry.edges import GRIPPER_MAX_OPENING

#: Distance from the hand frame to the point between the fingertip pads, along hand z [m].
TCP_OFFSET = 0.1034

#: The Panda's ready configuration (the Menagerie keyframe ``home``) [rad], gripper open.
HOME_Q = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])
#: Where the arm waits while the overhead camera looks (depth perception): the home posture
#: turned 160 deg about joint 1, so the arm stands behind the base, over the wedge of table
#: (+-45 deg about -x) where the sampler places no object, out of the camera's view of the rest.
#: ``look_q`` picks this or its mirror image (joint 1 negated), whichever is nearer.
LOOK_Q = np.array([2.79, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])
ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
ARM_ACTUATORS = tuple(f"actuator{i}" for i in range(1, 8))
#: The two finger joints (slides coupled by the tendon ``split``), 0 closed to ``FINGER_OPEN``.
FINGER_JOINTS = ("finger_joint1", "finger_joint2")
#: Opening of each finger at the gripper's full stroke [m]: half the hand's maximum opening,
#: the upper end of the finger joints' range in the model.
FINGER_OPEN = 0.5 * GRIPPER_MAX_OPENING
GRIPPER_ACTUATOR = "actuator8"
GRIPPER_OPEN = 255.0
GRIPPER_CLOSED = 0.0
GRIPPER_GAIN = 1000.0  # [N/m] on the finger tendon (stock: 100)


def gripper_command(opening: float) -> float:
    """The gripper actuator's command that holds each finger ``opening`` [m] open (the position
    servo on the finger tendon is linear: ``GRIPPER_CLOSED`` closed, ``GRIPPER_OPEN`` at
    ``FINGER_OPEN``)."""
    stroke = min(max(float(opening) / FINGER_OPEN, 0.0), 1.0)
    return GRIPPER_CLOSED + stroke * (GRIPPER_OPEN - GRIPPER_CLOSED)


def commanded_opening(command: float) -> float:
    """Each finger's opening [m] that a gripper ``command`` holds (inverse of
    :func:`gripper_command`)."""
    return FINGER_OPEN * (float(command) - GRIPPER_CLOSED) / (GRIPPER_OPEN - GRIPPER_CLOSED)


PAD_FRICTION = (1.5, 0.01, 0.0001)

#: Passive slippage joints of the ``slip`` variant: damping [N m s/rad] and armature [kg m^2].
#: Light damping lets the pads turn with the object without torsional friction (the study used
#: 1e-4); the armature keeps the tiny pad bodies numerically stable at the 2 ms timestep.
PAD_HINGE_DAMPING = 1e-4
PAD_HINGE_ARMATURE = 1e-5
VIRTUAL_JOINT_DAMPING = 1e-4
#: Passive joints the slip variant adds (none is actuated). They have no limits: the pads keep
#: the turn of every object pivoted before, so a limit (the Menagerie default range of +-166 deg)
#: would jam them after a few pivots (see docs/history.md, Slip joints without limits).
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
    for geom in pad_geoms(spec):
        geom.friction = PAD_FRICTION
    # Gravity compensation, as the real Panda's controller does: without it the position servos
    # sag under the arm's weight (see docs/history.md, Gravity compensation).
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


def pad_geoms(spec: mujoco.MjSpec) -> list[mujoco.MjsGeom]:
    """The ten fingertip pad boxes of a Panda spec, five per finger: on the finger bodies, or on
    their ``*_pad`` child bodies in the slip variant (:func:`add_slippage_joints`)."""
    out = []
    for finger in ("left_finger", "right_finger"):
        pad = spec.body(f"{finger}_pad")
        body = pad if pad is not None else spec.body(finger)
        out += [g for g in body.geoms if g.type == mujoco.mjtGeom.mjGEOM_BOX]
    return out


def arm_joint_limits(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper limits of the 7 arm joints in ``model``, each shape (7,) [rad]."""
    lower, upper = model.jnt_range[[model.joint(n).id for n in ARM_JOINTS]].T
    return lower.copy(), upper.copy()


def finger_qpos_adr(model: mujoco.MjModel) -> list[int]:
    """``qpos`` addresses of the two finger joints in ``model``."""
    return [int(model.joint(n).qposadr[0]) for n in FINGER_JOINTS]


@cache
def palm_extent() -> tuple[float, float]:
    """Where the palm is, seen from the tcp in the tcp frame G (``z_G`` along the fingers):
    its distance above the tcp along ``-z_G`` and its half-length along ``x_G`` [m], from the
    hand's collision mesh in the compiled model (37 and 32 mm for the Menagerie hand)."""
    model = panda_spec().compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    hand = model.body("hand").id
    R_WH, p_WH = data.xmat[hand].reshape(3, 3), data.xpos[hand]
    pts = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != hand or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        if model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue
        k = model.geom_dataid[g]
        v = model.mesh_vert[model.mesh_vertadr[k] : model.mesh_vertadr[k] + model.mesh_vertnum[k]]
        pts.append(v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g])
    local = (np.vstack(pts) - p_WH) @ R_WH  # the hand frame has the tcp's axes
    return float(TCP_OFFSET - local[:, 2].max()), float(np.abs(local[:, 0]).max())


def look_q(q_now: np.ndarray) -> np.ndarray:
    """The look posture (:data:`LOOK_Q`) on the side of joint 1's current angle."""
    q = LOOK_Q.copy()
    if q_now[0] < 0.0:
        q[0] = -q[0]
    return q
