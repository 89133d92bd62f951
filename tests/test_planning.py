"""Tests of approach planning: collision checks, RRTConnect around a box, trajectory timing."""

import itertools

import numpy as np
import pytest

from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.planning.ik import PandaIK
from reorient.planning.motion import (
    PANDA_ACCELERATION_LIMITS,
    PANDA_VELOCITY_LIMITS,
    SPEED_SCALE,
    CollisionChecker,
    JointTrajectory,
    plan_rrtconnect,
    time_parameterize,
)
from reorient.sim.panda import HOME_Q
from reorient.sim.scene import TABLE_Z, build_scene

BOX = ObjectSpec.cuboid(0.1, 0.1, 0.3)  # a tall box standing on the table in front of the robot


@pytest.fixture(scope="module")
def scene():
    return build_scene([BOX], [resting_pose_on_table(BOX, np.eye(3), [0.5, 0.0], TABLE_Z)])


@pytest.fixture(scope="module")
def ik() -> PandaIK:
    return PandaIK()


@pytest.fixture
def checker(scene) -> CollisionChecker:
    return CollisionChecker(scene, scene.make_data())


@pytest.fixture(scope="module")
def either_side(scene, ik) -> tuple[np.ndarray, np.ndarray]:
    """Two free configurations with the hand low on either side of the box."""
    qs = []
    for sign in (1.0, -1.0):
        seed = HOME_Q.copy()
        seed[0] = 0.8 * sign
        X_WG = ik.fk(seed)
        X_WG[2, 3] = 0.12
        res = ik.solve(X_WG, seed)
        assert res.success
        qs.append(res.q)
    return qs[0], qs[1]


def _hand_at(ik: PandaIK, p_W) -> np.ndarray:
    X_WG = ik.fk(HOME_Q)  # fingers down
    X_WG[:3, 3] = p_W
    res = ik.solve(X_WG, HOME_Q)
    assert res.success
    return res.q


def test_home_is_free(checker):
    assert checker.is_free(HOME_Q)
    assert checker.contacts(HOME_Q) == []


def test_hand_pushed_into_the_table_is_not_free(checker, ik):
    q = _hand_at(ik, [0.4, 0.3, -0.01])
    assert not checker.is_free(q)
    assert any("table" in a + b for a, b in checker.contacts(q))
    assert checker.is_free(_hand_at(ik, [0.4, 0.3, 0.1]))


def test_box_at_the_hand_is_not_free_unless_ignored(scene, ik):
    data = scene.make_data()
    X_WO = np.eye(4)
    X_WO[:3, 3] = ik.fk(HOME_Q)[:3, 3]
    scene.set_object_pose(data, 0, X_WO)
    checker = CollisionChecker(scene, data)
    assert not checker.is_free(HOME_Q)
    assert any("object_0" in a + b for a, b in checker.contacts(HOME_Q))
    assert checker.is_free(HOME_Q, ignore_objects={0})
    assert CollisionChecker(scene, data, ignore_objects={0}).is_free(HOME_Q)
    box = [scene.model.geom("object_0_geom").id]
    assert checker.min_distance_to(HOME_Q, box) < 0.0
    assert CollisionChecker(scene, scene.make_data()).min_distance_to(HOME_Q, box) > 0.05


def test_rrtconnect_goes_around_the_box(checker, either_side):
    q_a, q_b = either_side
    straight = np.linspace(q_a, q_b, 200)
    assert not all(checker.is_free(q) for q in straight)  # the box is in the way
    path = plan_rrtconnect(checker, q_a, q_b, seed=3)
    assert path is not None and path.ndim == 2 and path.shape[1] == 7
    np.testing.assert_allclose(path[0], q_a)
    np.testing.assert_allclose(path[-1], q_b)
    for p0, p1 in itertools.pairwise(path):
        n = int(np.ceil(np.max(np.abs(p1 - p0)) / 0.004)) + 1
        assert all(checker.is_free(q) for q in np.linspace(p0, p1, n))
    np.testing.assert_array_equal(path, plan_rrtconnect(checker, q_a, q_b, seed=3))


def _length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def _free_along(checker: CollisionChecker, path: np.ndarray, step: float = 0.004) -> bool:
    return all(
        checker.is_free(q)
        for p0, p1 in itertools.pairwise(path)
        for q in np.linspace(p0, p1, int(np.ceil(np.max(np.abs(p1 - p0)) / step)) + 1)
    )


def test_rrtconnect_takes_the_straight_segment_when_it_is_free(checker, either_side):
    q_a, _ = either_side
    q_b = HOME_Q.copy()
    assert all(checker.is_free(q) for q in np.linspace(q_a, q_b, 200))
    path = plan_rrtconnect(checker, q_a, q_b, seed=1)
    np.testing.assert_array_equal(path, np.array([q_a, q_b]))
    searched = plan_rrtconnect(checker, q_a, q_b, seed=1, direct=False)
    assert searched is not None and _free_along(checker, searched)
    assert _length(searched) >= _length(path) - 1e-9


def test_simplified_path_is_free_and_shorter_than_the_raw_one(checker, either_side):
    q_a, q_b = either_side
    raw = plan_rrtconnect(checker, q_a, q_b, seed=5, simplify=False)
    short = plan_rrtconnect(checker, q_a, q_b, seed=5)
    assert raw is not None and short is not None
    assert _free_along(checker, short)
    assert _length(short) <= _length(raw) + 1e-9  # (the rope shortcut may add waypoints)


def test_rrtconnect_without_time_returns_none(checker, either_side):
    assert plan_rrtconnect(checker, *either_side, timeout=1e-5) is None


def test_rrtconnect_rejects_bad_start_and_goal(checker, ik, either_side):
    q_a, _ = either_side
    in_table = _hand_at(ik, [0.4, 0.3, -0.01])
    with pytest.raises(ValueError, match=r"q_start is in collision.*table"):
        plan_rrtconnect(checker, in_table, q_a)
    beyond = HOME_Q.copy()
    beyond[3] = 0.5
    with pytest.raises(ValueError, match="q_goal is outside the joint limits"):
        plan_rrtconnect(checker, q_a, beyond)
    with pytest.raises(ValueError, match="Expected q_goal as 7"):
        plan_rrtconnect(checker, q_a, q_a[:3])


def _check_limits_by_finite_differences(traj: JointTrajectory, scale: float) -> None:
    dt = np.diff(traj.t)
    np.testing.assert_allclose(dt, dt[0])
    v = np.diff(traj.q, axis=0) / dt[0]
    a = np.diff(v, axis=0) / dt[0]
    assert np.all(np.abs(v) <= scale * PANDA_VELOCITY_LIMITS + 1e-9)
    assert np.all(np.abs(a) <= scale * PANDA_ACCELERATION_LIMITS * 1.01)


def test_time_parameterize_respects_limits_and_ends_at_rest():
    waypoints = np.array([HOME_Q, HOME_Q + 0.8, HOME_Q - [0.5, 0.2, 0.3, 0.1, 0.9, 0.4, 0.2]])
    traj = time_parameterize(waypoints, 0.002, speed_scale=0.5)
    assert np.all(np.abs(traj.qd) <= 0.5 * PANDA_VELOCITY_LIMITS + 1e-9)  # sampled velocities
    _check_limits_by_finite_differences(traj, 0.5)
    np.testing.assert_allclose(traj.q[0], waypoints[0])
    np.testing.assert_allclose(traj.q[-1], waypoints[-1])
    assert np.all(traj.qd[0] == 0.0) and np.all(traj.qd[-1] == 0.0)
    assert np.min(np.linalg.norm(traj.q - waypoints[1], axis=1)) < 1e-9  # stops at the waypoint
    fast = time_parameterize(waypoints, 0.002, speed_scale=1.0)
    assert fast.duration < traj.duration
    _check_limits_by_finite_differences(fast, 1.0)


def test_a_segment_that_moves_one_joint_only_is_timed_by_that_joint():
    # The joints that stay put set no bound (they once set a zero one, and ruckig refused).
    step = np.zeros(7)
    step[0] = 0.1
    traj = time_parameterize([HOME_Q, HOME_Q + step], 0.002)
    assert np.abs(traj.qd[:, 1:]).max() == 0.0 and traj.q[-1, 0] == pytest.approx(HOME_Q[0] + 0.1)
    _check_limits_by_finite_differences(traj, SPEED_SCALE)


def test_trajectories_concatenate_in_time():
    a = time_parameterize([HOME_Q, HOME_Q + 0.3])
    b = time_parameterize([HOME_Q + 0.3, HOME_Q])
    ab = a.concatenate(b)
    assert len(ab.t) == len(a.t) + len(b.t) - 1
    assert ab.duration == pytest.approx(a.duration + b.duration)
    np.testing.assert_allclose(ab.q[-1], HOME_Q)
    with pytest.raises(ValueError, match="does not start where"):
        a.concatenate(a)


def test_timing_rejects_bad_inputs():
    with pytest.raises(ValueError, match="Expected waypoints of shape"):
        time_parameterize(np.zeros((3, 6)))
    with pytest.raises(ValueError, match="speed_scale must be in"):
        time_parameterize([HOME_Q, HOME_Q + 0.1], speed_scale=0.0)
    with pytest.raises(ValueError, match="dt must be positive"):
        time_parameterize([HOME_Q], dt=-0.002)
