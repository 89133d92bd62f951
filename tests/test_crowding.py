"""Crowded tables: objects lying against each other, pairs at a gap, and the push that frees a
grasp blocked by a neighbour (reorient.planning.push, reorient.rollout.push)."""

import numpy as np
import pytest

from reorient.geometry.footprint import footprint, polygon_gap, polygon_overlap
from reorient.geometry.objects import ObjectSpec
from reorient.planning.ik import PandaIK
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import PlanningFailure, plan_pivot
from reorient.planning.push import (
    PUSH_STANDOFF,
    PUSH_TIP_HEIGHT,
    PUSH_YAWS,
    PUSHER_REACH,
    TIP_BELOW_TCP,
    push_start_pose,
)
from reorient.rollout.attempt import Rollout
from reorient.rollout.controller import Controller, settle
from reorient.rollout.episode import run_scene
from reorient.rollout.judge import tilt_deg
from reorient.rollout.moves import wait_for_rest
from reorient.rollout.order import handling_order, searched_order
from reorient.rollout.push import execute_push, plan_freeing_push
from reorient.rollout.results import ObjectResult, Spans
from reorient.sim.sampling import PAIR_LAYOUTS, lying_pose, sample_pair, scene_rng
from reorient.sim.scene import build_scene
from reorient.sim.scene_file import parse_scenes


def test_polygon_overlap_is_the_depth_that_parts_two_outlines():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert polygon_overlap(square, square + np.array([0.75, 0.0])) == pytest.approx(0.25)
    assert polygon_overlap(square, square + np.array([1.0, 0.0])) == 0.0  # touching
    assert polygon_overlap(square, square + np.array([1.5, 0.2])) == 0.0  # apart
    assert polygon_overlap(square, 0.5 * square + 0.25) == pytest.approx(0.75)  # inside


@pytest.mark.parametrize("layout", PAIR_LAYOUTS)
@pytest.mark.parametrize("gap", [0.0, 0.01, 0.03])
def test_a_pair_lies_parallel_at_the_gap_asked_for(layout, gap):
    first, second = sample_pair(["cuboid", "cylinder"], scene_rng(3, 1), gap, layout)
    a, b = footprint(first.spec, first.X_WO), footprint(second.spec, second.X_WO)
    assert polygon_gap(a, b) == pytest.approx(gap, abs=1e-6) and polygon_overlap(a, b) < 1e-6
    up0 = first.spec.upright_axes_W(first.X_WO)[0]
    up1 = second.spec.upright_axes_W(second.X_WO)[0]
    assert abs(up0 @ up1) == pytest.approx(1.0)  # parallel long axes
    centres = second.X_WO[:3, 3] - first.X_WO[:3, 3]
    along = abs(centres[:2] @ up0[:2]) / np.linalg.norm(centres[:2])
    assert along > 0.99 if layout == "end" else along < 1e-6
    with pytest.raises(ValueError, match=r"a pair is two kinds, a layout in"):
        sample_pair(["cuboid"], scene_rng(0, 0), gap, layout)


def test_a_bottle_in_a_pair_lies_on_a_resting_pose_and_stays_there():
    """Tipped over by hand the bottle rolled off its side into its neighbour as the scene
    settled; laid on a lying resting pose, parallel to its neighbour, it stays where it was put."""
    for i in range(3):
        placed = sample_pair(["bottle", "cylinder"], scene_rng(1, i), 0.01, "side")
        up = [p.spec.upright_axes_W(p.X_WO)[0] for p in placed]
        assert abs(up[0] @ up[1]) > 0.999
        scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=True)
        data = scene.make_data()
        settle(scene, data)
        for k, p in enumerate(placed):
            moved = np.linalg.norm(scene.object_pose(data, k)[:2, 3] - p.X_WO[:2, 3])
            assert moved < 0.005, (i, p.spec.kind, moved)


@pytest.mark.parametrize("yaw", PUSH_YAWS)
def test_the_pusher_starts_behind_the_object_low_on_its_flank(yaw):
    box = ObjectSpec.cuboid(0.04, 0.06, 0.16)
    X_WO = lying_pose(box, 0.0, [0.5, 0.0])
    X = push_start_pose(box, X_WO, [0.0, 1.0], 0.0, yaw)
    axis, sign = yaw
    R = X[:3, :3]
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-12)  # fingers down
    np.testing.assert_allclose(R[:, "xy".index(axis)], [0.0, sign, 0.0], atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    rear = footprint(box, X_WO)[:, 1].min()
    assert X[1, 3] == pytest.approx(rear - PUSH_STANDOFF - PUSHER_REACH[axis])
    assert X[2, 3] - TIP_BELOW_TCP == pytest.approx(PUSH_TIP_HEIGHT)
    assert X[0, 3] == pytest.approx(0.5)  # centred across the push


def test_a_push_frees_a_grasp_blocked_by_a_neighbour_lying_against_it():
    """Two cylinders lying flank to flank 10 mm apart: every grasp of the first meets the second
    (a finger's hull reaches 15 to 26 mm beyond its pad); a push slides one of them along its
    axis, neither tips, and then the first object's pivot plans."""
    a, b = ObjectSpec.cylinder(0.023, 0.20), ObjectSpec.cylinder(0.033, 0.16)
    X_a = lying_pose(a, 30.0, [0.0, -0.55])
    up = a.upright_axes_W(X_a)[0][:2]
    across = np.array([-up[1], up[0]]) / np.linalg.norm(up)
    X_b = lying_pose(b, 30.0, X_a[:2, 3] + (0.023 + 0.033 + 0.010) * across)
    scene = build_scene([a, b], [X_a, X_b], slip=True)
    data = scene.make_data()
    settle(scene, data)
    ctrl, ik = Controller(scene, data), PandaIK()
    run = Rollout(scene, ctrl, ik, "slip", "quintic", 0, Spans())

    def plan():
        checker = CollisionChecker(scene, data)
        return plan_pivot(a, scene.object_pose(data, 0), 0, ik, scene.arm_q(data),
                          scene.table_z, mode="slip", checker=checker)  # fmt: skip

    with pytest.raises(PlanningFailure) as blocked:
        plan()
    assert blocked.value.blockers == {1}
    before = [scene.object_pose(data, k) for k in range(2)]
    push = plan_freeing_push(run, 0, [1], {0, 1}, None)
    res = ObjectResult(0, a.kind, a.label(), "slip", before[0])
    execute_push(run, res, push, seed=1)
    # Its motions were checked against the Panda's limits like a pivot's, and named.
    assert res.limit_ratio is not None and res.limit_worst.endswith(")")
    assert "(push" in res.limit_worst
    wait_for_rest(scene, ctrl, [0, 1])
    after = [scene.object_pose(data, k) for k in range(2)]
    moved = np.linalg.norm(after[push.target][:2, 3] - before[push.target][:2, 3])
    assert 0.5 * push.distance < moved < push.distance + 0.03
    for spec, X in zip((a, b), after, strict=True):
        assert tilt_deg(spec, X) == pytest.approx(90.0, abs=5.0)  # still lying: neither tipped
    assert plan().object_index == 0


#: A bottle and a tall cuboid lying flank to flank 10 mm apart (scripts/crowded_pairs.py,
#: side by side, seed 1, scene 6).
SIDE_BY_SIDE = [
    {"kind": "bottle", "position": [-0.430249, -0.54493, 0.033311],
     "orientation": [0.66598391, 0.66598391, -0.23762456, -0.23762456]},
    {"kind": "cuboid", "dimensions": [0.035765, 0.103169, 0.233688],
     "position": [-0.489457, -0.496516, 0.051585],
     "orientation": [0.66598391, 0.66598391, -0.23762456, -0.23762456]},
]  # fmt: skip


def test_the_order_search_stands_up_first_the_neighbour_whose_removal_frees_a_grasp():
    """The fixed rule handles the bottle first, but the tall cuboid lying beside it blocks its
    every grasp (the palm meets the cuboid); standing at its goal, the cuboid frees it. The
    search hands the cuboid first, and both stand up."""
    placed = parse_scenes({"scenes": [{"objects": SIDE_BY_SIDE}]})[0]
    scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=True)
    data = scene.make_data()
    settle(scene, data)
    ik = PandaIK()
    run = Rollout(scene, Controller(scene, data), ik, "slip", "quintic", 0, Spans())
    results = [
        ObjectResult(i, p.spec.kind, p.spec.label(), "slip", scene.object_pose(data, i))
        for i, p in enumerate(placed)
    ]
    first = handling_order(scene, data, [None, None])
    assert first == [0, 1] and searched_order(run, results, [None, None], first) == [1, 0]

    def plan(i, believed=None):
        checker = CollisionChecker(scene, data, believed=believed)
        return plan_pivot(placed[i].spec, scene.object_pose(data, i), i, ik, scene.arm_q(data),
                          scene.table_z, mode="slip", checker=checker)  # fmt: skip

    with pytest.raises(PlanningFailure) as blocked:
        plan(0)
    assert blocked.value.blockers == {1}
    cuboid = plan(1)
    assert plan(0, {1: (cuboid.X_WO_goal, np.eye(4), placed[1].spec)}).object_index == 0
    result = run_scene(placed, mode="slip", ik=ik, seed=6)
    assert [o.metrics.success for o in result.objects] == [True, True]
    assert [o.pushes for o in result.objects] == [0, 0]


def test_the_fingers_clearance_to_a_neighbour_grows_with_the_gap():
    from reorient.geometry.edges import choose_pivot_edge
    from reorient.geometry.objects import object_box
    from reorient.planning.grasp import FINGER_HULL, finger_clearance, grasp_candidates

    held = ObjectSpec.cuboid(0.04, 0.06, 0.16)
    X = lying_pose(held, 0.0, [0.5, 0.0])
    box = object_box(held, X)
    screw = choose_pivot_edge(box, held.upright_axes_W(X), 0.0)
    grasp = grasp_candidates(box, screw, X, 0.0)[0]
    assert finger_clearance(grasp, 0.025, []) == float("inf")
    u = screw.u / np.linalg.norm(screw.u)  # the closing axis: a neighbour beside the flank
    clearances = []
    for gap in (0.005, 0.02, 0.04, 0.08):
        X_n = X.copy()
        X_n[:3, 3] += u * (0.04 + gap)  # an equal box, ``gap`` beyond the held one's flank
        clearances.append(finger_clearance(grasp, 0.025, [object_box(held, X_n)]))
    assert clearances == sorted(clearances) and clearances[0] < 0.0 < clearances[-1]
    # The hull reaches 0.005 + 0.026 beyond the face at an opening of 0.025 on a 0.04 wide box.
    outer = 0.025 - 0.02 + FINGER_HULL[1][1]
    assert clearances[-1] == pytest.approx(0.08 - outer, abs=1e-6)


def test_an_object_off_the_table_before_its_turn_is_labelled_so():
    """A cuboid laid over the table's edge falls to the floor as the scene settles: it is
    `not_on_table` (not `no_edge`, as when its box was asked for a pivot edge on the table)."""
    from reorient.geometry.objects import resting_pose_on_table
    from reorient.sim.sampling import PlacedObject
    from reorient.sim.scene import TABLE_X

    spec = ObjectSpec.cuboid(0.05, 0.05, 0.2)
    R = lying_pose(spec, 0.0, [0.0, 0.0])[:3, :3]
    over = resting_pose_on_table(spec, R, [TABLE_X[1] + 0.05, 0.3], 0.0)
    result = run_scene([PlacedObject(spec, over)], mode="slip")
    (obj,) = result.objects
    assert obj.metrics is not None and obj.metrics.failure == "not_on_table", obj.detail
    assert "off the table before its turn" in obj.detail
    assert obj.extras["initial_gap_m"] is None  # alone on the table


@pytest.mark.parametrize("gap", [0.0, 0.01])
def test_rows_record_each_objects_gap_to_its_nearest_neighbour_as_the_scene_starts(gap):
    from reorient.perception.perceive import PerceptionConfig
    from reorient.rollout.episode import _starting_results

    placed = sample_pair(["cuboid", "cuboid"], scene_rng(3, 2), gap, "side")
    scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=True)
    data = scene.make_data()
    settle(scene, data)
    results = _starting_results(scene, data, placed, "slip", PerceptionConfig())
    gaps = [r.extras["initial_gap_m"] for r in results]
    assert gaps[0] == gaps[1] == pytest.approx(gap, abs=1e-3)  # as placed, once settled
