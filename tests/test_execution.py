"""The controller's control law and hold behaviour, against a plain step-by-step reference loop.

The reference is the textbook loop: before every physics step write ``ctrl = q_ref + (kv/kp)
qd_ref`` (``q_ref`` while holding) and the gripper command, step once, call the callbacks. The
controller's precomputed and batched loops must give bit-identical physics and traces.
"""

import mujoco
import numpy as np
import pytest

from reorient.geometry.objects import ObjectSpec
from reorient.planning.motion import JointTrajectory
from reorient.planning.pivot import PlanningFailure
from reorient.rollout.controller import (
    GRIPPER_RAMP,
    GRIPPER_SETTLE,
    Controller,
    _index,
    settle,
)
from reorient.rollout.moves import START_LIMIT_SLACK, approach
from reorient.rollout.results import Spans
from reorient.sim.panda import (
    FINGER_OPEN,
    GRIPPER_CLOSED,
    GRIPPER_OPEN,
    HOME_Q,
    arm_joint_limits,
    finger_qpos_adr,
)
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import build_scene


@pytest.fixture(scope="module")
def scene():
    cuboid = ObjectSpec.cuboid(0.05, 0.06, 0.16)
    return build_scene([cuboid], [lying_pose(cuboid, 30.0, [0.5, 0.1])])


@pytest.fixture
def data(scene):
    d = scene.make_data()
    settle(scene, d, max_time=0.3)
    return d


def _trajectory(q0: np.ndarray, dt: float, n: int = 301) -> JointTrajectory:
    """A smooth motion of every arm joint from ``q0`` and back to rest (about 0.15 rad)."""
    t = dt * np.arange(n)
    w = 2 * np.pi / t[-1]
    amp = np.linspace(0.05, 0.15, 7)
    q = q0 + amp * (1 - np.cos(w * t))[:, None]
    qd = amp * (w * np.sin(w * t))[:, None]
    return JointTrajectory(t, q, qd)


class Reference:
    """The step-by-step loop the controller must reproduce."""

    def __init__(self, scene, data):
        self.scene, self.data = scene, data
        m, ids = scene.model, scene.arm_actuator_ids
        self.ff = m.actuator_biasprm[ids, 2] / m.actuator_biasprm[ids, 1]
        self.gripper = float(data.ctrl[scene.gripper_actuator_id])
        self.t, self.X_WG = [], []

    def step(self, q_ref, qd_ref=None):
        d = self.data
        d.ctrl[self.scene.arm_actuator_ids] = q_ref if qd_ref is None else q_ref + self.ff * qd_ref
        d.ctrl[self.scene.gripper_actuator_id] = self.gripper
        mujoco.mj_step(self.scene.model, d)

    def sample(self):
        self.t.append(float(self.data.time))
        self.X_WG.append(self.scene.tcp_pose(self.data))


def _same_state(a: mujoco.MjData, b: mujoco.MjData) -> None:
    assert a.time == b.time
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.qvel, b.qvel)
    np.testing.assert_array_equal(a.ctrl, b.ctrl)


def test_arm_actuators_are_written_through_a_slice_when_contiguous(scene):
    assert _index(np.array([0, 1, 2])) == slice(0, 3)
    np.testing.assert_array_equal(_index(np.array([0, 2, 3])), [0, 2, 3])
    np.testing.assert_array_equal(_index(np.array([2, 1])), [2, 1])
    ctrl = Controller(scene, scene.make_data())
    idx = np.arange(scene.model.nu)[ctrl._arm]
    np.testing.assert_array_equal(idx, scene.arm_actuator_ids)


def test_follow_applies_the_control_law_at_every_step(scene, data):
    dt = scene.model.opt.timestep
    traj = _trajectory(scene.arm_q(data), dt)
    seen = []
    ctrl = Controller(scene, data, callbacks=[lambda d: seen.append(d.ctrl.copy())])
    trace = ctrl.follow(traj)
    assert len(seen) == len(traj.t) == ctrl.steps
    arm = np.array(seen)[:, scene.arm_actuator_ids]
    np.testing.assert_array_equal(arm, traj.q + ctrl.feedforward * traj.qd)
    assert np.all(np.array(seen)[:, scene.gripper_actuator_id] == ctrl.gripper_ctrl)
    np.testing.assert_array_equal(ctrl.q_hold, traj.q[-1])
    n = len(traj.t)
    assert len(trace.t) == len(set(range(0, n, 10)) | {n - 1})


@pytest.mark.parametrize("with_callback", [False, True])
def test_follow_hold_and_gripper_match_the_reference_loop(scene, data, with_callback):
    ref_data = mujoco.MjData(scene.model)
    mujoco.mj_copyData(ref_data, scene.model, data)
    calls = []
    cbs = [lambda d: calls.append(d.time)] if with_callback else []
    ctrl = Controller(scene, data, callbacks=cbs)
    ref = Reference(scene, ref_data)
    dt = scene.model.opt.timestep
    traj = _trajectory(scene.arm_q(data), dt)

    trace = ctrl.follow(traj, trace_every=7)
    for k in range(len(traj.t)):
        ref.step(traj.q[k], traj.qd[k])
        if k % 7 == 0 or k == len(traj.t) - 1:
            ref.sample()
    _same_state(data, ref_data)
    assert trace.t == ref.t
    np.testing.assert_array_equal(np.array(trace.X_WG), np.array(ref.X_WG))

    ref.t, ref.X_WG = [], []
    trace = ctrl.hold(0.123)  # 62 steps: the batched path ends between two samples
    n = round(0.123 / dt)
    for k in range(n):
        ref.step(traj.q[-1])
        if k % 10 == 0:
            ref.sample()
    _same_state(data, ref_data)
    assert trace.t == ref.t
    np.testing.assert_array_equal(np.array(trace.X_WG), np.array(ref.X_WG))

    ctrl.gripper(close=True)
    n = round(GRIPPER_RAMP / dt)
    start = ref.gripper
    for k in range(n):
        ref.gripper = start + (GRIPPER_CLOSED - start) * (k + 1) / n
        ref.step(traj.q[-1])
    ref.gripper = GRIPPER_CLOSED
    for _ in range(round(GRIPPER_SETTLE / dt)):
        ref.step(traj.q[-1])
    _same_state(data, ref_data)
    assert ctrl.gripper_ctrl == GRIPPER_CLOSED

    total = len(traj.t) + round(0.123 / dt) + n + round(GRIPPER_SETTLE / dt)
    assert ctrl.steps == total
    assert len(calls) == (total if with_callback else 0)


def test_hold_with_watch_traces_the_object(scene, data):
    ctrl = Controller(scene, data)
    t0, dt = data.time, scene.model.opt.timestep
    trace = ctrl.hold(0.05, watch=0, trace_every=5)  # 25 steps, traced after steps 1, 6, ..., 21
    t, X_WG, X_WO = trace.arrays()
    assert len(t) == len(X_WG) == len(X_WO) == 5
    np.testing.assert_allclose(t - t0, dt * np.array([1, 6, 11, 16, 21]))
    assert data.time == pytest.approx(t0 + 25 * dt)
    np.testing.assert_allclose(X_WO[-1], scene.object_pose(data, 0), atol=1e-4)  # at rest


def test_gripper_settles_after_a_close_only(scene, data):
    ctrl = Controller(scene, data)
    ramp, settle_steps = round(GRIPPER_RAMP / ctrl.dt), round(GRIPPER_SETTLE / ctrl.dt)
    ctrl.gripper(close=True)  # from open: the whole stroke
    assert ctrl.steps == ramp + settle_steps
    opening = ctrl.finger_opening() / (2 * FINGER_OPEN)  # nothing between the fingers: ~0
    ctrl.gripper(close=False)  # from where the fingers are, at the same rate; no settle
    assert ctrl.steps == ramp + settle_steps + round((1 - opening) * ramp)
    assert ctrl.gripper_ctrl == GRIPPER_OPEN


def test_gripper_opens_from_the_fingers_position_not_the_closed_command(scene, data):
    """Holding an object, the fingers stop at its width: opening spends no time ramping the
    command through the part of the stroke the object fills."""
    ctrl = Controller(scene, data)
    ctrl.gripper(close=True)
    ctrl.data.qpos[finger_qpos_adr(scene.model)] = 0.5 * FINGER_OPEN  # as if holding 40 mm
    steps = ctrl.steps
    ctrl.gripper(close=False)
    assert ctrl.steps - steps == round(0.5 * GRIPPER_RAMP / ctrl.dt)


def test_an_approach_starts_from_a_limit_the_arm_is_a_hair_past(scene):
    """An arm held on a joint limit settles about 1e-6 rad past it (the limit is a soft
    constraint); the next approach plans from the limit, while a start farther out than
    ``START_LIMIT_SLACK`` stays an error."""
    data = scene.make_data()
    settle(scene, data, max_time=0.3)
    ctrl = Controller(scene, data)
    upper = arm_joint_limits(scene.model)[1]
    for past, ok in ((1e-6, True), (0.5 * START_LIMIT_SLACK, True), (2 * START_LIMIT_SLACK, False)):
        data.qpos[scene.arm_qpos_adr] = HOME_Q
        data.qpos[scene.arm_qpos_adr[0]] = upper[0] + past
        mujoco.mj_forward(scene.model, data)
        if ok:
            approach(scene, ctrl, HOME_Q, 0, Spans())
            ctrl.hold(0.5)
            np.testing.assert_allclose(scene.arm_q(data), HOME_Q, atol=2e-3)
        else:
            with pytest.raises(PlanningFailure, match="q_start is outside the joint limits"):
                approach(scene, ctrl, HOME_Q, 0, Spans())
