"""The robot's clearance above the table: the lowest point of its collision geoms.

Nothing is simulated: each configuration is put through ``mj_kinematics`` on a scratch
``MjData`` of the robot alone, and each collision geom's lowest point is read from its shape.
The tcp height is no substitute for it: the tcp lies between the fingertips, while the fingertips
reach about 1 cm past it and the palm, with a rigid grasp, swings back toward the table as the
hand turns with the object.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cache

import mujoco
import numpy as np
import numpy.typing as npt

from reorient.sim.panda import ARM_JOINTS, FINGER_JOINTS, FINGER_OPEN, SLIP_JOINTS, panda_spec

#: The robot bodies nearest the object, whose lowest point notebook 03 checks against the table.
DISTAL_BODIES = ("link5", "link6", "link7", "hand", "left_finger", "right_finger")
#: Bodies that make up "the hand" for :func:`hand_lowest_z` (with their ``*_pad`` children).
HAND_BODIES = ("hand", "left_finger", "right_finger")
#: The pivot's clearance is checked at every k-th planned waypoint (and the last): 21 of 60.
CLEARANCE_EVERY = 3


def geom_lowest_z(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Height of the lowest point of geom ``g`` at the current kinematics (``data``) [m].

    Meshes use their vertices (the convex hull MuJoCo collides with has the same lowest point),
    boxes their half sizes, spheres, capsules and cylinders their radius and half length.
    """
    R, p = data.geom_xmat[g].reshape(3, 3), data.geom_xpos[g]
    size = model.geom_size[g]
    kind = model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        k = model.geom_dataid[g]
        a = model.mesh_vertadr[k]
        v = model.mesh_vert[a : a + model.mesh_vertnum[k]]
        return float((v @ R[2] + p[2]).min())
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return float(p[2] - np.abs(R[2]) @ size)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(p[2] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return float(p[2] - abs(R[2, 2]) * size[1] - size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return float(
            p[2] - abs(R[2, 2]) * size[1] - np.sqrt(max(0.0, 1.0 - R[2, 2] ** 2)) * size[0]
        )
    raise ValueError(f"geom {g}: unsupported type {kind} (mesh, box, sphere, capsule, cylinder)")


def body_collision_geoms(model: mujoco.MjModel, bodies: Sequence[str]) -> dict[str, list[int]]:
    """Collision geoms of each body, including those of its child bodies named ``{body}_*``.

    A collision geom is one that can collide (``contype`` or ``conaffinity`` non-zero): the stock
    Panda puts them in geom group 3, but the slip variant's pad boxes sit in group 0 on the child
    bodies ``left_finger_pad`` and ``right_finger_pad``, which are counted with their finger.
    """
    out: dict[str, list[int]] = {}
    for name in bodies:
        b = model.body(name).id
        owners = {b} | {
            c
            for c in range(model.nbody)
            if model.body_parentid[c] == b and model.body(c).name.startswith(f"{name}_")
        }
        out[name] = [
            g
            for g in range(model.ngeom)
            if model.geom_bodyid[g] in owners
            and (model.geom_contype[g] != 0 or model.geom_conaffinity[g] != 0)
        ]
    return out


def robot_lowest_points(
    model: mujoco.MjModel,
    q: npt.ArrayLike,
    bodies: Sequence[str] = DISTAL_BODIES,
    finger_opening: float = FINGER_OPEN,
    joint_q: Mapping[str, npt.ArrayLike] | None = None,
) -> dict[str, np.ndarray]:
    """Height of the lowest point of each body's collision geoms along a joint path [m].

    Runs ``mj_kinematics`` on a scratch ``MjData`` per configuration; nothing is simulated.

    Args:
        model: A model holding the Panda (e.g. ``PandaIK().model``), joints ``joint1..7`` in it.
        q: Arm configurations, shape (n, 7) [rad].
        bodies: Names of the bodies to measure (see :func:`body_collision_geoms`).
        finger_opening: Position of each finger joint [m].
        joint_q: Positions of further joints by name, each shape (n,) (e.g. the slip variant's
            pad hinges) [rad or m]; joints not given stay at ``qpos0``.

    Returns:
        Body name -> lowest z of its collision geoms, shape (n,) [m].
    """
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    data = mujoco.MjData(model)
    geoms = body_collision_geoms(model, bodies)
    arm = [model.joint(n).qposadr[0] for n in ARM_JOINTS]
    fingers = [model.joint(n).qposadr[0] for n in FINGER_JOINTS]
    extra = {
        int(model.joint(n).qposadr[0]): np.broadcast_to(np.asarray(v, dtype=float), len(Q))
        for n, v in (joint_q or {}).items()
    }
    out = {name: np.full(len(Q), np.inf) for name in bodies}
    for k, qk in enumerate(Q):
        data.qpos[arm] = qk
        data.qpos[fingers] = finger_opening
        for adr, v in extra.items():
            data.qpos[adr] = v[k]
        mujoco.mj_kinematics(model, data)
        for name, gs in geoms.items():
            for g in gs:
                out[name][k] = min(out[name][k], geom_lowest_z(model, data, g))
    return out


@cache
def _hand_model(slip: bool) -> tuple[mujoco.MjModel, dict[str, np.ndarray]]:
    """The robot alone (rigid or slip variant), compiled once per process, and the slip hinges'
    axes in the hand frame (empty for the rigid model)."""
    model = panda_spec(slip=slip).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    R_WH = data.xmat[model.body("hand").id].reshape(3, 3)
    axes = {
        name: R_WH.T @ data.xaxis[model.joint(name).id]
        for name in SLIP_JOINTS
        if slip and name.endswith("pad_hinge")
    }
    return model, axes


def hand_lowest_z(
    q: npt.ArrayLike,
    finger_opening: float,
    slip: bool = False,
    R_WH: npt.ArrayLike | None = None,
    turn_W: npt.ArrayLike | None = None,
) -> np.ndarray:
    r"""Lowest point of the hand and finger collision geoms at arm configurations ``q`` [m].

    In the slip variant the pads turn with the object about the closing axis while the hand keeps
    its orientation, so each pad hinge is set to the object's rotation about it,
    :math:`\phi_k = a_W \cdot \omega_k` with :math:`a_W = R_{WH} a_H` the hinge axis in world
    and :math:`\omega_k` the object's rotation vector since the grasp closed.

    Args:
        q: Arm configurations, shape (n, 7) [rad].
        finger_opening: Position of each finger joint [m] (half the grasp width).
        slip: Measure the rotational-slippage variant of the robot.
        R_WH: Hand orientation at each configuration, shape (n, 3, 3) (slip only).
        turn_W: The object's rotation vector at each configuration, shape (n, 3) [rad] (slip
            only; None: the pads stay at zero).

    Returns:
        The lowest z of the hand, both fingers and their pads at each configuration, (n,) [m].
    """
    model, hinge_axes_H = _hand_model(slip)
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    joint_q: dict[str, np.ndarray] = {}
    if slip and turn_W is not None:
        if R_WH is None:
            raise ValueError("slip pads need the hand orientation R_WH with turn_W")
        R = np.asarray(R_WH, dtype=float)
        w = np.asarray(turn_W, dtype=float)
        joint_q = {name: np.einsum("nij,j,ni->n", R, a_H, w) for name, a_H in hinge_axes_H.items()}
    low = robot_lowest_points(model, Q, HAND_BODIES, finger_opening, joint_q)
    return np.min(np.stack(list(low.values())), axis=0)
