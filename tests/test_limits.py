"""The Panda's published limits and the validator of a 1 kHz command stream against them."""

import mujoco
import numpy as np
import pytest

from reorient.geometry.objects import ObjectSpec
from reorient.geometry.screw import time_scaling
from reorient.planning.analytic_ik import flange_fk
from reorient.planning.limits import (
    CARTESIAN_ROTATION_LIMITS,
    CARTESIAN_TRANSLATION_LIMITS,
    COMMAND_DT,
    LIMIT_NAMES,
    PANDA_ACCELERATION_LIMITS,
    PANDA_JERK_LIMITS,
    PANDA_POSITION_MAX,
    PANDA_VELOCITY_LIMITS,
    joint_torques,
    resample,
    validate,
)
from reorient.sim.panda import HOME_Q
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import build_scene


def _move(q0, dq, duration, timing="quintic"):
    """A rest-to-rest move from ``q0`` by ``dq`` over ``duration`` at the command rate."""
    s = time_scaling(np.linspace(0.0, 1.0, round(duration / COMMAND_DT) + 1), timing)
    return np.asarray(q0) + s[:, None] * np.asarray(dq)


def test_a_slow_rest_to_rest_move_is_within_every_limit():
    q = _move(HOME_Q, [0.5, -0.3, 0.2, 0.4, -0.3, 0.2, 0.6], 3.0)
    report = validate(q)
    assert report.ok and set(report.ratios) == set(LIMIT_NAMES) - {"torque", "torque rate"}
    assert max(report.ratios.values()) < 0.5


def test_each_joint_limit_broken_on_purpose_is_caught():
    past_end = HOME_Q.copy()
    past_end[3] = PANDA_POSITION_MAX[3] + 0.01
    assert validate(np.stack([past_end, past_end])).ratios["position"] > 1.0
    # A quintic move's peak velocity is 1.875 times the mean: joint 2 at 1.1 times its limit
    # (2.39 rad/s, which turns the flange within its 2.5 rad/s).
    dq = np.zeros(7)
    dq[1] = 1.1 * PANDA_VELOCITY_LIMITS[1] / 1.875
    report = validate(_move(HOME_Q, dq, 1.0))
    assert report.ratios["velocity"] == pytest.approx(1.1, rel=1e-2) and not report.ok
    assert report.worst == "velocity joint 2: 1.10"
    # A linear move starts and stops with a step in velocity: its acceleration and jerk spike.
    dq = np.zeros(7)
    dq[1] = 0.05
    report = validate(_move(HOME_Q, dq, 1.0, "linear"))
    assert report.ratios["acceleration"] > 1.0 and report.ratios["jerk"] > 1.0
    assert report.ratios["velocity"] < 0.1
    # Bang-bang: joint 1 accelerates at 0.6 of its limit, then brakes as hard. Within the
    # acceleration limit, but its steps (0.6, then 1.2 of the limit within 1 ms) break the jerk's.
    a = np.zeros((401, 7))
    a[1:201, 0], a[201:, 0] = (
        0.6 * PANDA_ACCELERATION_LIMITS[0],
        -0.6 * PANDA_ACCELERATION_LIMITS[0],
    )
    q = HOME_Q + np.cumsum(np.cumsum(a, axis=0) * COMMAND_DT, axis=0) * COMMAND_DT
    report = validate(q)
    assert report.ratios["acceleration"] == pytest.approx(0.6)
    step = 1.2 * PANDA_ACCELERATION_LIMITS[0] / COMMAND_DT
    assert report.ratios["jerk"] == pytest.approx(step / PANDA_JERK_LIMITS[0])
    assert report.ratios["jerk"] > 1.0 and not report.ok


def test_the_flanges_rotation_and_translation_are_checked():
    # Joint 7 alone turns the flange about its own axis at the joint's speed.
    n = 2000
    w = 0.98 * PANDA_VELOCITY_LIMITS[6]  # 2.56 rad/s: within the joint's limit, past 2.5
    q = np.repeat(HOME_Q[None], n, axis=0)
    q[:, 6] += w * COMMAND_DT * np.arange(n)
    report = validate(q)
    assert report.ratios["rotation velocity"] == pytest.approx(w / CARTESIAN_ROTATION_LIMITS[0])
    assert report.ratios["velocity"] < 1.0 < report.ratios["rotation velocity"]
    # Joint 1 alone carries the flange on a circle about the base's axis.
    q = np.repeat(HOME_Q[None], n, axis=0)
    q[:, 0] += 1.0 * COMMAND_DT * np.arange(n)
    radius = np.linalg.norm(flange_fk(HOME_Q)[:2, 3])
    v = validate(q).ratios["translation velocity"] * CARTESIAN_TRANSLATION_LIMITS[0]
    assert v == pytest.approx(1.0 * radius, rel=1e-4)


def test_the_torque_of_a_static_pose_is_gravity_compensation():
    spec = ObjectSpec.cuboid(0.05, 0.06, 0.15)
    scene = build_scene([spec], [lying_pose(spec, 0.0, [0.5, 0.1])])
    model = scene.model
    dofs = np.array([model.jnt_dofadr[model.joint(f"joint{k}").id] for k in range(1, 8)])
    data = mujoco.MjData(model)
    q = HOME_Q + 0.3
    data.qpos[model.jnt_qposadr[model.dof_jntid[dofs]]] = q
    mujoco.mj_forward(model, data)
    gravity = data.qfrc_bias[dofs]
    tau = joint_torques(model, q[None], np.zeros((1, 7)), np.zeros((1, 7)), dofs)
    np.testing.assert_allclose(tau[0], gravity, atol=1e-9)
    assert np.abs(gravity[1:4]).max() > 1.0  # the shoulder and elbow hold the arm up
    report = validate(np.stack([q, q]), model, dofs)
    assert report.ok and 0.0 < report.ratios["torque"] < 1.0


def test_resample_follows_a_trajectory_at_the_command_rate():
    t = np.linspace(0.0, 1.0, 51)
    q = np.outer(np.sin(t), np.ones(7))
    qd = np.outer(np.cos(t), np.ones(7))
    out = resample(t, q, qd)
    assert out.shape == (1001, 7)
    np.testing.assert_allclose(out[:, 0], np.sin(np.linspace(0.0, 1.0, 1001)), atol=1e-7)
    with pytest.raises(ValueError, match=r"expected joint positions of shape"):
        validate(np.zeros((5, 6)))


def test_an_approach_is_timed_within_the_flanges_limits_too():
    """A path that spins the wrist's three joints together: each joint within 0.8 of its
    limits would turn the flange past its 2.5 rad/s; the timing keeps the flange within 0.8."""
    from reorient.planning.motion import SPEED_SCALE, time_parameterize

    q1 = HOME_Q + np.array([0.0, 0.0, 0.0, 0.0, 1.5, 1.5, 1.5])
    traj = time_parameterize(np.stack([HOME_Q, q1]), COMMAND_DT)
    report = validate(resample(traj.t, traj.q, traj.qd))
    assert report.ok
    assert report.ratios["rotation velocity"] == pytest.approx(SPEED_SCALE, abs=0.02)
    assert report.ratios["velocity"] < SPEED_SCALE  # the flange's limit binds, not a joint's


def test_every_rollout_checks_its_executed_motions():
    from reorient.rollout.episode import run_scene
    from reorient.rollout.rows import trial_row
    from reorient.sim.sampling import PlacedObject

    spec = ObjectSpec.cuboid(0.05, 0.06, 0.16)
    result = run_scene([PlacedObject(spec, lying_pose(spec, 30.0, [0.5, 0.1]))], mode="slip")
    row = trial_row(result.objects[0], 0, 0, result.wall_s)
    assert row["limits_ok"] is True
    name, ratio = row["limit_worst"].rsplit(": ", 1)
    assert name.split()[0] in {n.split()[0] for n in LIMIT_NAMES}
    assert 0.5 < float(ratio.split()[0]) <= 1.0 and ratio.endswith(")")
