"""The rotational-slippage variant: its joints, and a pivot that keeps the hand's orientation."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import ObjectSpec
from reorient.geometry.screw import time_scaling
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import SLIP_PRESS_DEPTH, plan_pivot, slip_press
from reorient.rollout.episode import run_scene
from reorient.sim.panda import ARM_JOINTS, HOME_Q, SLIP_JOINTS
from reorient.sim.sampling import PlacedObject, lying_pose
from reorient.sim.scene import TABLE_Z, build_scene

#: Bound on the hand's orientation change during a slip-mode pivot [deg].
HAND_ORIENTATION_BOUND_DEG = 5.0
CUBOID = ObjectSpec.cuboid(0.05, 0.06, 0.16)


@pytest.fixture(scope="module")
def slip_scene():
    return build_scene([CUBOID], [lying_pose(CUBOID, 30, [0.5, 0.1])], slip=True)


def test_variant_adds_three_passive_hinges_on_the_closing_axis(slip_scene):
    m = slip_scene.model
    data = slip_scene.make_data()
    X_WG = slip_scene.tcp_pose(data)
    for name in SLIP_JOINTS:
        j = m.joint(name)
        assert j.type == mujoco.mjtJoint.mjJNT_HINGE
        axis_W = data.xaxis[j.id]
        assert abs(abs(axis_W @ X_WG[:3, 1]) - 1.0) < 1e-9, name  # along the closing axis
        # Each hinge axis passes through the tcp's closing line (the line between the pads).
        offset = data.xanchor[j.id] - X_WG[:3, 3]
        assert np.linalg.norm(offset - (offset @ X_WG[:3, 1]) * X_WG[:3, 1]) < 2e-3, name
    virtual = m.joint("virtual_grasp_hinge")
    np.testing.assert_allclose(data.xanchor[virtual.id], X_WG[:3, 3], atol=1e-9)
    # Only the 7 arm joints and the finger tendon are actuated; the slip joints are passive.
    joint_targets = {
        m.joint(int(m.actuator_trnid[a, 0])).name
        for a in range(m.nu)
        if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
    }
    assert joint_targets == set(ARM_JOINTS)
    assert not joint_targets & set(SLIP_JOINTS)
    # The pads moved into the hinged bodies: the fingers keep no box geoms of their own.
    for finger in ("left_finger", "right_finger"):
        boxes = [
            g for g in range(m.ngeom)
            if m.geom_bodyid[g] == m.body(finger).id and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        ]  # fmt: skip
        assert not boxes
        assert m.body(f"{finger}_pad").geomnum[0] == 5


def test_slip_plan_keeps_the_hand_orientation_and_follows_the_arc():
    ik = PandaIK()
    X_WO = lying_pose(CUBOID, 30, [0.5, 0.1])
    plan = plan_pivot(CUBOID, X_WO, 0, ik, HOME_Q, TABLE_Z, mode="slip")
    R0 = plan.X_WG_path[0, :3, :3]
    s = time_scaling(np.linspace(0.0, 1.0, len(plan.X_WG_path)), plan.timing)
    press = slip_press(s, plan.screw.theta)
    assert press[0] == 0.0 and press.max() == pytest.approx(SLIP_PRESS_DEPTH, rel=1e-6)
    for X, dz in zip(plan.X_WG_path, press, strict=True):
        np.testing.assert_allclose(X[:3, :3], R0, atol=1e-12)
        # The grasp point, but for the press straight down, stays at a fixed distance from the
        # edge axis.
        d = X[:3, 3] + [0.0, 0.0, dz] - plan.screw.point
        d0 = plan.X_WG_path[0, :3, 3] - plan.screw.point
        assert (
            abs(
                np.linalg.norm(np.cross(d, plan.screw.u))
                - np.linalg.norm(np.cross(d0, plan.screw.u))
            )
            < 1e-9
        )


def test_slip_rollout_turns_the_object_in_the_grasp_with_the_hand_nearly_fixed():
    (obj,) = run_scene([PlacedObject(CUBOID, lying_pose(CUBOID, 30, [0.5, 0.1]))], "slip").objects
    assert obj.metrics.success, obj.detail
    _, X_WG, _ = obj.pivot_trace.arrays()
    turn = Rotation.from_matrix(X_WG[0, :3, :3].T @ X_WG[:, :3, :3]).magnitude()
    assert np.degrees(turn.max()) < HAND_ORIENTATION_BOUND_DEG
    assert obj.extras["grasp_turn_deg"] > 60.0  # the object turned in the fingers instead
