"""Trial metrics on hand-made final states in a real compiled scene (teleported, zero velocity)."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import ObjectSpec, lowest_point_height, resting_pose_on_table
from reorient.rollout.controller import settle
from reorient.rollout.judge import (
    EXCLUDED_LABELS,
    FAILURE_REASONS,
    TrialMetrics,
    judge,
    position_error_m,
    robot_contacts,
    rotation_error_rad,
    seed_score,
    tilt_deg,
    yaw_error_deg,
)
from reorient.sim.scene import TABLE_Z, build_scene

CUBOID = ObjectSpec.cuboid(0.05, 0.06, 0.16)
CYLINDER = ObjectSpec.cylinder(0.03, 0.14)
BOTTLE = ObjectSpec.bottle()
XY = ([0.45, -0.3], [0.45, 0.0], [0.45, 0.3])  # far enough apart not to touch each other


def _rot(axis: str, deg: float) -> np.ndarray:
    return Rotation.from_euler(axis, deg, degrees=True).as_matrix()


def _pose(R, p) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, p
    return X


@pytest.fixture(scope="module")
def scene():
    objs = [CUBOID, CYLINDER, BOTTLE]
    poses = [
        resting_pose_on_table(o, np.eye(3), xy, TABLE_Z) for o, xy in zip(objs, XY, strict=True)
    ]
    return build_scene(objs, poses)


def _judge_at(scene, i, X, failure="", X_planned=None):
    """Teleport object i to X (others upright in their places), forward, judge against X."""
    data = scene.make_data()
    scene.set_object_pose(data, i, X)
    mujoco.mj_forward(scene.model, data)
    X_planned = X if X_planned is None else X_planned
    X_initial = X_planned.copy()
    X_initial[:3, 3] += [0.0, 0.0, 0.1]  # a 10 cm planned displacement
    return judge(scene, data, i, X_planned, X_initial, failure)


def test_upright_cuboid_succeeds(scene):
    m = _judge_at(scene, 0, resting_pose_on_table(CUBOID, np.eye(3), XY[0], TABLE_Z))
    assert m.success and m.failure == ""
    assert m.tilt_deg == pytest.approx(0.0, abs=1e-9)
    assert m.seed_score == pytest.approx(100.0)
    assert m.touching == ()
    assert m.to_dict()["failure"] == "" and m.to_dict()["touching"] == []


@pytest.mark.parametrize(("deg", "ok"), [(4.0, True), (6.0, False)])
def test_tilt_threshold_on_a_resting_cuboid(scene, deg, ok):
    m = _judge_at(scene, 0, resting_pose_on_table(CUBOID, _rot("x", deg), XY[0], TABLE_Z))
    assert m.tilt_deg == pytest.approx(deg)
    assert abs(m.lowest_point_m) < 1e-9
    assert m.success is ok
    assert m.failure == ("" if ok else "tipped")


def test_upside_down_bottle_has_tilt_180_and_fails(scene):
    m = _judge_at(scene, 2, resting_pose_on_table(BOTTLE, _rot("x", 180), XY[2], TABLE_Z))
    assert m.tilt_deg == pytest.approx(180.0)
    assert not m.success and m.failure == "tipped"


def test_upright_bottle_succeeds(scene):
    m = _judge_at(scene, 2, resting_pose_on_table(BOTTLE, np.eye(3), XY[2], TABLE_Z))
    assert m.success, m


@pytest.mark.parametrize("deg", [0.0, 180.0])
def test_cylinder_upright_either_way_up_succeeds(scene, deg):
    m = _judge_at(scene, 1, resting_pose_on_table(CYLINDER, _rot("x", deg), XY[1], TABLE_Z))
    assert m.tilt_deg == pytest.approx(0.0, abs=1e-6)
    assert m.success, m


def test_settled_upright_objects_succeed(scene):
    data = scene.make_data()
    settle(scene, data, max_time=1.0, min_time=1.0)
    for i in range(3):
        X = scene.object_pose(data, i)
        assert judge(scene, data, i, X, X).success


def test_floating_object_is_not_on_table(scene):
    X = resting_pose_on_table(CUBOID, np.eye(3), XY[0], TABLE_Z)
    X[2, 3] += 0.02
    m = _judge_at(scene, 0, X)
    assert m.failure == "not_on_table"
    assert m.lowest_point_m == pytest.approx(0.02)


def test_moving_object_is_unstable_before_not_on_table(scene):
    data = scene.make_data()
    X = resting_pose_on_table(CYLINDER, np.eye(3), XY[1], TABLE_Z)
    scene.set_object_pose(data, 1, X)
    data.qvel[scene.qvel_adr[1] : scene.qvel_adr[1] + 3] = [0.05, 0.0, 0.0]
    mujoco.mj_forward(scene.model, data)
    m = judge(scene, data, 1, X, X)
    assert m.failure == "unstable" and m.speed_m_s == pytest.approx(0.05)
    X[2, 3] += 0.02  # floating and moving: unstable is judged first
    scene.set_object_pose(data, 1, X)
    data.qvel[scene.qvel_adr[1] + 3 : scene.qvel_adr[1] + 6] = [0.0, 0.0, 0.5]
    mujoco.mj_forward(scene.model, data)
    m = judge(scene, data, 1, X, X)
    assert m.failure == "unstable" and m.angular_speed_rad_s == pytest.approx(0.5)


def test_object_in_the_gripper_is_a_collision(scene):
    data = scene.make_data()
    X_WG = scene.tcp_pose(data)  # 16 cm long axis along the fingers, into the hand
    scene.set_object_pose(data, 0, X_WG)
    mujoco.mj_forward(scene.model, data)
    names = robot_contacts(scene, data, 0)
    assert names and set(names) <= {"hand", "left_finger", "right_finger"}
    m = judge(scene, data, 0, X_WG, X_WG)
    assert m.failure == "collision"  # before not_on_table: it is high above the table
    assert m.touching == tuple(names)
    assert robot_contacts(scene, scene.make_data(), 0) == []


def test_failure_passed_in_takes_precedence(scene):
    X = resting_pose_on_table(CUBOID, np.eye(3), XY[0], TABLE_Z)
    m = _judge_at(scene, 0, X, failure="ik")
    assert not m.success and m.failure == "ik"
    assert m.tilt_deg == pytest.approx(0.0, abs=1e-9) and m.seed_score == pytest.approx(100.0)
    with pytest.raises(ValueError, match="valid failures"):
        _judge_at(scene, 0, X, failure="oops")


def test_failure_reasons_are_fixed():
    assert FAILURE_REASONS[:4] == ("no_edge", "grasp", "ik", "plan")
    assert {
        "tipped",
        "not_on_table",
        "unstable",
        "collision",
        "disturbed",
        "error",
        "perception",
        "push",
    } <= set(FAILURE_REASONS)
    assert len(set(FAILURE_REASONS)) == len(FAILURE_REASONS) == 16
    assert set(EXCLUDED_LABELS) == {"already_upright", "unreachable"}
    assert set(EXCLUDED_LABELS) <= set(FAILURE_REASONS)
    assert "failure" in TrialMetrics.__dataclass_fields__


def test_seed_score_perfect_decreasing_and_clipped():
    X_i = _pose(_rot("x", 90), [0.5, 0.0, 0.03])
    X_p = _pose(np.eye(3), [0.5, 0.1, 0.08])  # displacement sqrt(0.01 + 0.0025)
    d = position_error_m(X_p, X_i)
    assert seed_score(X_p, X_p, X_i) == pytest.approx(100.0)
    half = _pose(np.eye(3), X_p[:3, 3] + [0.5 * d, 0.0, 0.0])
    assert seed_score(half, X_p, X_i) == pytest.approx(75.0)
    tilted = _pose(_rot("y", 45), X_p[:3, 3])
    assert seed_score(tilted, X_p, X_i) == pytest.approx(75.0)
    scores = [
        seed_score(_pose(_rot("z", a), X_p[:3, 3] + [e, 0, 0]), X_p, X_i)
        for a, e in [(0, 0), (5, 0.005), (20, 0.02), (60, 0.06)]
    ]
    assert np.all(np.diff(scores) < 0)
    far = _pose(_rot("x", 180), X_p[:3, 3] + [1.0, 0.0, 0.0])
    assert seed_score(far, X_p, X_i) == 0.0  # raw formula: 100 * (-1 + 1 - 1 / d) / 2 < 0


def test_yaw_and_rotation_errors():
    X_p = _pose(_rot("x", 90), [0.5, 0.0, 0.03])
    X_f = _pose(_rot("z", 10) @ X_p[:3, :3], X_p[:3, 3])
    assert yaw_error_deg(X_f, X_p) == pytest.approx(10.0)
    assert np.degrees(rotation_error_rad(X_f, X_p)) == pytest.approx(10.0)
    assert yaw_error_deg(_pose(_rot("z", -170) @ X_p[:3, :3], [0, 0, 0]), X_p) == pytest.approx(170)
    tilt_only = _pose(_rot("y", 7) @ X_p[:3, :3], X_p[:3, 3])
    assert yaw_error_deg(tilt_only, X_p) == pytest.approx(0.0, abs=1e-9)
    # A cylinder spun about its own axis (or flipped end for end) has no error of either kind.
    up = _pose(np.eye(3), [0.5, 0.0, 0.07])
    spun = _pose(_rot("z", 33), up[:3, 3])
    flipped = _pose(_rot("x", 180) @ _rot("z", 12), up[:3, 3])
    for X in (spun, flipped):
        assert rotation_error_rad(X, up, CYLINDER) == pytest.approx(0.0, abs=1e-9)
        assert yaw_error_deg(X, up, CYLINDER) == pytest.approx(0.0, abs=1e-6)
    assert np.degrees(rotation_error_rad(spun, up)) == pytest.approx(33.0)
    lying = _pose(_rot("x", 90), up[:3, 3])
    turned = _pose(_rot("z", 25) @ _rot("x", 90) @ _rot("z", 40), up[:3, 3])
    assert np.degrees(rotation_error_rad(turned, lying, CYLINDER)) == pytest.approx(25.0)
    assert yaw_error_deg(turned, lying, CYLINDER) == pytest.approx(25.0)


def test_lowest_point_matches_resting_pose_and_sampled_cylinder(rng):
    for obj in (CUBOID, CYLINDER, BOTTLE):
        for R in Rotation.random(5, random_state=rng.integers(1 << 31)).as_matrix():
            X = resting_pose_on_table(obj, R, [0.5, 0.0], TABLE_Z)
            assert lowest_point_height(obj, X, TABLE_Z) == pytest.approx(0.0, abs=1e-9)
            assert 0.0 <= tilt_deg(obj, X) <= 180.0
    R = Rotation.from_euler("x", 37, degrees=True).as_matrix()
    X = _pose(R, [0.0, 0.0, 0.2])
    r, h = CYLINDER.size
    t = np.linspace(0, 2 * np.pi, 20001)
    rims = [
        np.stack([r * np.cos(t), r * np.sin(t), np.full_like(t, s * h / 2)], 1) for s in (-1, 1)
    ]
    z = (np.concatenate(rims) @ R.T)[:, 2] + 0.2
    assert lowest_point_height(CYLINDER, X, TABLE_Z) == pytest.approx(z.min(), abs=1e-7)
