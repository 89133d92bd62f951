"""Depth perception in the loop: beliefs from estimated boxes, the frame that relabels them, the
closed-loop rollout (rows, recording), and a perception failure labelled, not raised."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.evaluation.stats import summarize
from reorient.geometry.mesh_object import object_model
from reorient.geometry.objects import (
    ALL_KINDS,
    PERCEIVED_KINDS,
    ObjectSpec,
    object_box,
    resting_pose_on_table,
)
from reorient.perception.estimate import ObjectEstimate
from reorient.perception.fit import EstimatedBox
from reorient.perception.perceive import (
    Perceiver,
    PerceptionConfig,
    belief,
    belief_errors,
    body_frame_to_true,
    perceived_success,
    perceived_tilt_ok,
)
from reorient.planning.ik import PandaIK
from reorient.rollout.controller import settle
from reorient.rollout.episode import run_scene
from reorient.rollout.look import needs_second_look, second_look_pose
from reorient.rollout.recording import verify_recording
from reorient.rollout.rows import ROW_KEYS, trial_row
from reorient.sim.panda import LOOK_Q, look_q
from reorient.sim.sampling import PlacedObject, lying_pose
from reorient.sim.scene import TABLE_Z, build_scene

#: The bottle's believed box centre within this of the truth [m].
MM_BOTTLE = 0.006


@pytest.fixture(scope="module")
def ik():
    return PandaIK()


def _estimate(center_xy, yaw, extents):
    ext = np.asarray(extents, dtype=float)
    box = EstimatedBox(np.array([*center_xy, TABLE_Z + 0.5 * ext[2]]), yaw, ext, 1000)
    return ObjectEstimate(box, np.zeros((0, 3)))


def test_a_lying_cuboid_belief_is_its_box_with_the_long_side_up():
    est = _estimate([0.5, 0.1], 0.3, [0.20, 0.06, 0.04])
    b = belief("cuboid", est, TABLE_Z)
    assert b.spec.kind == "cuboid"
    np.testing.assert_allclose(sorted(b.spec.size), [0.04, 0.06, 0.20])
    assert b.spec.size[2] == pytest.approx(0.20)  # body z, the up axis, is the longest side
    np.testing.assert_allclose(b.X_WO[:3, 2], [np.cos(0.3), np.sin(0.3), 0.0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(b.X_WO[:3, :3]), 1.0)
    box = object_box(b.spec, b.X_WO)
    np.testing.assert_allclose(box.vertices[:, 2].min(), TABLE_Z, atol=1e-12)  # on the table
    assert not perceived_tilt_ok(b, 5.0)
    standing = belief("cuboid", _estimate([0.5, 0.1], 0.3, [0.06, 0.04, 0.20]), TABLE_Z)
    assert perceived_tilt_ok(standing, 5.0)


def test_a_cylinder_belief_takes_its_axis_along_the_longest_side():
    b = belief("cylinder", _estimate([0.4, -0.2], 1.0, [0.15, 0.052, 0.048]), TABLE_Z)
    r, h = b.spec.size
    assert r == pytest.approx(0.025) and h == pytest.approx(0.15)
    np.testing.assert_allclose(abs(b.X_WO[:3, 2] @ [np.cos(1.0), np.sin(1.0), 0.0]), 1.0)


def test_the_relabelling_frame_maps_the_belief_axes_onto_the_true_body_axes():
    true_spec = ObjectSpec.cuboid(0.05, 0.04, 0.20)
    R_true = Rotation.from_euler("xz", [90.0, 35.0], degrees=True).as_matrix()
    X_true = resting_pose_on_table(true_spec, R_true, [0.5, 0.0], TABLE_Z)
    box = object_box(true_spec, X_true)
    # The box as a camera would see it, a little off: its sides in another order.
    horiz = sorted(box.extents[[0, 2]], reverse=True)
    yaw = np.arctan2(X_true[1, 2], X_true[0, 2]) + np.radians(1.0)
    b = belief("cuboid", _estimate(X_true[:2, 3] + 0.002, yaw, [*horiz, 0.04]), TABLE_Z)
    T = body_frame_to_true(b.spec, b.X_WO, X_true)
    P = T[:3, :3]
    assert set(np.abs(P).sum(0)) == {1.0} and set(np.abs(P).sum(1)) == {1.0}  # signed permutation
    R_judged = (b.X_WO @ T)[:3, :3]
    angle = np.degrees(Rotation.from_matrix(R_judged.T @ R_true).magnitude())
    assert angle < 2.0  # only the perception's yaw error is left
    np.testing.assert_allclose((b.X_WO @ T)[:3, 3], b.X_WO[:3, 3])  # the belief's position kept
    assert perceived_success(b, b.X_WO, 95.0, 0.01) and not perceived_success(None, b.X_WO, 5, 1)


@pytest.mark.parametrize("yaw_deg", [30.0, 200.0])
def test_a_lying_bottle_is_believed_cap_first_within_millimetres(yaw_deg):
    bottle = ObjectSpec.bottle()
    scene = build_scene([bottle], [lying_pose(bottle, yaw_deg, [0.5, -0.15])])
    data = scene.make_data()
    settle(scene, data)
    data.qpos[scene.arm_qpos_adr] = LOOK_Q
    mujoco.mj_forward(scene.model, data)
    perceiver = Perceiver(scene, PerceptionConfig("depth"), np.random.default_rng(1),
                          cameras=("overhead",))  # fmt: skip
    (b,) = perceiver.beliefs(data)
    perceiver.close()
    X = scene.object_pose(data, 0)
    errors = belief_errors(bottle, X, b, TABLE_Z)
    assert errors["est_up_error_deg"] < 10.0  # the cap's direction
    assert errors["est_center_error_m"] < MM_BOTTLE


def test_bad_perception_settings_name_the_valid_choices():
    with pytest.raises(ValueError, match="valid: truth, depth"):
        PerceptionConfig("lidar")
    with pytest.raises(ValueError, match="valid: geometric, render"):
        PerceptionConfig("depth", segmentation="oracle")
    with pytest.raises(ValueError, match=">= 0 mm"):
        PerceptionConfig("depth", depth_noise_mm=-1.0)


def test_the_look_posture_is_within_the_joint_limits_on_either_side():
    lower, upper = PandaIK().lower, PandaIK().upper
    for q in (LOOK_Q, look_q(-np.ones(7))):
        assert np.all(q >= lower) and np.all(q <= upper)
    assert look_q(-np.ones(7))[0] == -LOOK_Q[0]


def test_a_rollout_with_depth_perception_plans_from_what_it_sees(ik, tmp_path, entities):
    obj = ObjectSpec.cuboid(0.05, 0.04, 0.16)
    path = tmp_path / "depth.rrd"
    result = run_scene(
        [PlacedObject(obj, lying_pose(obj, 30, [0.5, 0.1]))], mode="slip", ik=ik,
        perception=PerceptionConfig("depth", depth_noise_mm=1.0), rrd_path=path,
    )  # fmt: skip
    (res,) = result.objects
    assert res.metrics is not None and res.metrics.success, res.detail
    assert res.perceived_success is True  # the robot saw it upright at its goal
    row = trial_row(res, 0, 0, result.wall_s)
    assert set(row) <= set(ROW_KEYS) and row["perception"] == "depth"
    assert 0.0 <= row["est_center_error_m"] < 0.01 and row["est_up_error_deg"] < 5.0
    assert result.timings["perceive_s"] > 0.0
    # The belief's size is the box's, not the simulator's.
    assert res.belief is not None and res.belief.spec.size != obj.size
    summary = summarize([row])["slip"]["cuboid"]
    assert summary["est_center_error_m_median"] == row["est_center_error_m"]
    assert summary["perceived_agreement"] == 1.0
    verify_recording(path)
    ents = entities(path)
    assert "/perception/overhead/depth" in ents
    obj_path = "/world/perception/object_0_cuboid"
    assert {
        f"{obj_path}/points",
        f"{obj_path}/estimated_box/edges",
        f"{obj_path}/true_box/edges",
    } <= ents


def test_an_object_hidden_by_a_neighbour_is_a_labelled_perception_failure(ik):
    # A low box behind a tall standing one, as seen from the overhead camera: every ray to it
    # passes through the tall box (the renderer shows none of its pixels).
    wall = ObjectSpec.cuboid(0.06, 0.24, 0.30)
    low = ObjectSpec.cuboid(0.04, 0.03, 0.16)
    placed = [
        PlacedObject(wall, resting_pose_on_table(wall, np.eye(3), [0.70, 0.0], TABLE_Z)),
        PlacedObject(low, lying_pose(low, 90, [0.80, 0.0])),
    ]
    result = run_scene(placed, mode="slip", ik=ik, perception=PerceptionConfig("depth"))
    standing, hidden = result.objects
    assert standing.metrics is not None and standing.metrics.failure == "already_upright"
    assert hidden.metrics is not None and hidden.metrics.failure == "perception"
    assert "not seen" in hidden.detail and hidden.pivot_trace is None
    row = trial_row(hidden, 0, 0, result.wall_s)
    assert row["est_center_error_m"] is None and row["perceived_success"] is None


def test_truth_rows_say_so_and_carry_no_estimates(ik):
    obj = ObjectSpec.cuboid(0.05, 0.04, 0.16)
    result = run_scene([PlacedObject(obj, lying_pose(obj, 30, [0.5, 0.1]))], "slip", ik=ik)
    row = trial_row(result.objects[0], 0, 0, result.wall_s)
    assert row["perception"] == "truth" and row["perceived_success"] is None
    assert all(row[k] is None for k in row if k.startswith("est_"))


def test_one_rule_says_which_kinds_the_cameras_can_perceive():
    assert PERCEIVED_KINDS == ALL_KINDS  # every registered kind has an estimator
    PerceptionConfig(source="depth").check_kinds(list(ALL_KINDS))
    with pytest.raises(ValueError, match=r"Unknown object kind .teapot.; valid kinds"):
        PerceptionConfig(source="depth").check_kinds(["cuboid", "teapot"])


def _looked_at_from_overhead(spec, X):
    scene = build_scene([spec], [X])
    data = scene.make_data()
    settle(scene, data)
    data.qpos[scene.arm_qpos_adr] = LOOK_Q
    mujoco.mj_forward(scene.model, data)
    return scene, data


def test_a_second_look_with_the_wrist_camera_sharpens_a_box_at_the_grasp_limit():
    box = ObjectSpec.cuboid(0.0695, 0.045, 0.15)  # 0.5 mm inside the gripper's 70 mm limit
    scene, data = _looked_at_from_overhead(box, lying_pose(box, 35.0, [0.55, 0.12]))
    perceiver = Perceiver(scene, PerceptionConfig("depth"), np.random.default_rng(3),
                          cameras=("overhead",))  # fmt: skip
    (first,) = perceiver.beliefs(data)
    assert needs_second_look(first) and first.looks == 1
    q = PandaIK().solve_with_seeds(second_look_pose(scene, data, first), [LOOK_Q])
    assert q.success
    data.qpos[scene.arm_qpos_adr] = q.q
    mujoco.mj_forward(scene.model, data)
    fused = perceiver.second_look(data, first)
    assert fused is not None and fused.looks == 2
    # A later look fuses the look cameras only, not the wrist camera where the arm left it.
    assert set(perceiver.look(data).depth) == {"overhead"}
    perceiver.close()
    assert len(fused.estimate.points) > 5 * len(first.estimate.points)  # the near camera's
    X = scene.object_pose(data, 0)
    before = belief_errors(box, X, first, TABLE_Z)
    after = belief_errors(box, X, fused, TABLE_Z)
    assert after["est_extent_error_m"] < before["est_extent_error_m"]
    assert after["est_center_error_m"] < before["est_center_error_m"]
    assert after["est_extent_error_m"] < 0.001
    # A box well inside the limit needs no second look.
    small = ObjectSpec.cuboid(0.04, 0.03, 0.12)
    scene, data = _looked_at_from_overhead(small, lying_pose(small, 10.0, [0.5, -0.1]))
    perceiver = Perceiver(scene, PerceptionConfig("depth"), np.random.default_rng(0),
                          cameras=("overhead",))  # fmt: skip
    (b,) = perceiver.beliefs(data)
    perceiver.close()
    assert not needs_second_look(b)


def test_a_scan_from_depth_is_stood_up_from_a_lying_pose(ik):
    spec = ObjectSpec.scan("sugar_box")
    graph = object_model(spec).graph
    pose = next(p for p in graph.poses if graph.plan(p.index))  # lying, with a plan upright
    result = run_scene(
        [PlacedObject(spec, pose.X_WO([0.5, 0.1], TABLE_Z))], mode="slip", ik=ik,
        perception=PerceptionConfig("depth"),
    )  # fmt: skip
    (res,) = result.objects
    assert res.metrics is not None and res.metrics.success, res.detail
    row = trial_row(res, 0, 0, result.wall_s)
    assert row["looks"] == 1 and row["est_up_error_deg"] < 5.0


def test_an_object_with_no_model_is_stood_up_from_what_the_cameras_see(ik):
    """A box whose kind the robot is not told: planned from the hull of two looks (overhead, and
    the wrist camera from above), stood on its tallest face, judged on the true box."""
    box = ObjectSpec.cuboid(0.05, 0.04, 0.14)
    placed = PlacedObject(box, lying_pose(box, 20.0, [0.5, 0.1]), unknown=True)
    result = run_scene([placed], mode="slip", ik=ik, perception=PerceptionConfig("depth"))
    (res,) = result.objects
    assert res.metrics is not None and res.metrics.success, res.detail
    assert res.belief is not None and res.belief.spec.is_seen_hull and res.belief.looks == 2
    assert res.goal_up_O is not None and abs(abs(res.goal_up_O[2]) - 1.0) < 1e-6  # its long axis
    row = trial_row(res, 0, 0, result.wall_s)
    assert row["unknown"] and row["object"] == "cuboid"
    assert 0.95 <= row["seen_volume_ratio"] < 1.5 and row["seen_outside_m"] < 0.005
    with pytest.raises(ValueError, match="depth perception"):
        run_scene([placed], mode="slip", ik=ik)
