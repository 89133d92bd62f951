"""The scene runner's rules: objects already upright are not trials, an object moved after it
passed its own check is labelled ``disturbed`` with the index of the object being handled then
(one moved before keeps its own label), planning failures are retried after the neighbours, and
the handling order lets a blocked grasp go first."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import reorient.rollout.episode as episode
from reorient.evaluation.stats import summarize
from reorient.geometry.edges import choose_pivot_edge
from reorient.geometry.objects import OBJECT_KINDS, ObjectSpec, object_box, resting_pose_on_table
from reorient.planning.ik import PandaIK
from reorient.rollout.episode import run_scene
from reorient.rollout.judge import GOAL_DISTANCE, disturbed, goal_distance_m, tilt_deg
from reorient.rollout.order import handling_order
from reorient.rollout.rows import trial_row
from reorient.sim.sampling import PlacedObject, lying_pose, sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z, build_scene


@pytest.fixture(scope="module")
def ik():
    return PandaIK()


def _rows(result):
    return [trial_row(o, 0, 0, result.wall_s) for o in result.objects]


def test_an_object_upright_at_the_start_is_not_a_trial(ik):
    standing = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    X = resting_pose_on_table(standing, np.eye(3), [0.5, 0.1], TABLE_Z)
    result = run_scene([PlacedObject(standing, X)], mode="slip", ik=ik)
    (obj,) = result.objects
    assert obj.metrics is not None and obj.metrics.failure == "already_upright"
    assert obj.attempts == 0 and obj.cycle_s is None and obj.plan is None
    summary = summarize(_rows(result))
    assert summary["slip"]["cuboid"]["trials"] == 0
    assert summary["slip"]["cuboid"]["excluded"] == {"already_upright": 1}


def test_an_object_moved_before_it_passed_its_own_check_keeps_its_own_label(ik):
    # Object 1 is too wide for the hand: no graspable pivot leads upright from its face, so it is
    # labelled unreachable before anything moves. While object 0 is being pivoted, a per-step
    # callback shoves object 1 across the table: it keeps its own label, not "disturbed".
    box = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    wide = ObjectSpec.cuboid(0.095, 0.05, 0.15)
    placed = [
        PlacedObject(box, lying_pose(box, 0, [0.5, 0.0])),
        PlacedObject(wide, lying_pose(wide, 90, [0.45, -0.3])),
    ]
    pushed = []

    def shove(data):
        # After the first object's pivot has begun (its approach takes a few seconds).
        if 4.0 < data.time < 4.1:
            a = result_scene.qvel_adr[1]
            data.qvel[a : a + 3] = [0.0, -0.5, 0.0]
            pushed.append(data.time)

    result_scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=True)
    result = run_scene(placed, mode="slip", ik=ik, callbacks=[shove])
    assert pushed, "the shove happened"
    first, second = result.objects
    assert first.metrics is not None and first.metrics.success, first.detail
    assert second.disturbed_by is None
    assert second.metrics is not None and second.metrics.failure == "unreachable"  # too wide
    assert _rows(result)[1]["disturbed_by"] is None


def test_an_object_moved_after_it_passed_its_own_check_is_disturbed_by_the_one_handled(ik):
    # Object 0 stands up; while object 1 is handled, a callback shoves object 0 along +y, away
    # from object 1: object 0 ends "disturbed", attributed to object 1.
    box = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    placed = [
        PlacedObject(box, lying_pose(box, 0, [0.5, 0.05])),
        PlacedObject(box, lying_pose(box, 90, [0.45, -0.3])),
    ]
    scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed], slip=True)
    upright_at = []

    def watch(data):  # when object 0 first stands upright (tilt under 5 deg)
        if not upright_at and tilt_deg(box, scene.object_pose(data, 0)) < 5.0:
            upright_at.append(data.time)

    plain = run_scene(placed, mode="slip", ik=ik, callbacks=[watch])
    assert plain.objects[0].interim_success and upright_at
    # Its own check comes after the retreat and a hold; object 1's handling takes seconds more.
    t_shove = upright_at[0] + 3.0
    pushed = []

    def shove(data):
        if t_shove < data.time < t_shove + 0.1:
            a = scene.qvel_adr[0]
            data.qvel[a : a + 3] = [0.0, 0.6, 0.0]
            pushed.append(data.time)

    result = run_scene(placed, mode="slip", ik=ik, callbacks=[shove])
    first = result.objects[0]
    assert pushed and first.interim_success
    assert first.disturbed_by == 1
    assert first.metrics is not None and first.metrics.failure == "disturbed"
    assert _rows(result)[0]["disturbed_by"] == 1


def test_disturbed_rule_thresholds():
    box = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    X = lying_pose(box, 0, [0.5, 0.0])
    nudged, moved, turned, off = X.copy(), X.copy(), X.copy(), X.copy()
    nudged[0, 3] += 0.003
    moved[0, 3] += 0.01
    turned[:3, :3] = Rotation.from_euler("z", 8, degrees=True).as_matrix() @ X[:3, :3]
    off[2, 3] -= 0.2
    assert not disturbed(box, X, nudged, TABLE_Z)
    assert disturbed(box, X, moved, TABLE_Z)
    assert disturbed(box, X, turned, TABLE_Z)
    assert disturbed(box, X, off, TABLE_Z)
    far = X.copy()
    far[1, 3] += GOAL_DISTANCE + 0.001
    assert goal_distance_m(far, X) > GOAL_DISTANCE >= goal_distance_m(nudged, X)


def _blocked_scene():
    """Object 0 lies along x; object 1 lies across its near end, 20 mm from its side, where the
    open fingers of object 0's grasp come down. Object 1 stands up farther along +y."""
    a = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    b = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    X_a = resting_pose_on_table(
        a, Rotation.from_euler("y", 90, degrees=True).as_matrix(), [0.5, 0.0], TABLE_Z
    )
    X_b = resting_pose_on_table(
        b, Rotation.from_euler("x", 90, degrees=True).as_matrix(), [0.44, 0.12], TABLE_Z
    )
    return [PlacedObject(a, X_a), PlacedObject(b, X_b)]


@pytest.mark.parametrize("search", [False, True])
def test_a_grasp_blocked_by_a_neighbour_succeeds_once_it_is_stood_up(ik, monkeypatch, search):
    """In the fixed order object 0 is blocked at first and planned again (after a push of its
    neighbour still lying, or once object 1 stood up); the order search hands object 1 first,
    whose removal frees object 0."""
    if not search:
        monkeypatch.setattr(episode, "searched_order", lambda run, res, edges, first: list(first))
    placed = _blocked_scene()
    box = object_box(placed[0].spec, placed[0].X_WO)
    far = choose_pivot_edge(box, placed[0].spec.upright_axes_W(placed[0].X_WO), TABLE_Z)
    result = run_scene(placed, mode="slip", ik=ik, edges=[far.edge_index, None])
    a, b = result.objects
    assert b.metrics is not None and b.metrics.success, b.detail
    # Fixed order: blocked at first, then pushed or planned again once object 1 stood up.
    assert (a.attempts == 1 and a.pushes == 0) if search else a.attempts >= 2
    assert a.metrics is not None and a.metrics.success, a.detail
    assert a.cycle_s is not None and a.cycle_s > 0.0
    assert _rows(result)[0]["attempts"] == a.attempts


def test_handling_order_puts_a_blocked_grasp_first():
    # Object 0 stands up where object 1's fingers must go: object 1 goes first.
    a = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    b = ObjectSpec.cuboid(0.05, 0.05, 0.15)
    R = Rotation.from_euler("y", 90, degrees=True).as_matrix()
    X_a = resting_pose_on_table(a, R, [0.42, 0.0], TABLE_Z)  # its far end at x = 0.495
    X_b = resting_pose_on_table(b, R, [0.60, 0.0], TABLE_Z)  # grasped at its near end, x = 0.54
    scene = build_scene([a, b], [X_a, X_b])
    data = scene.make_data()
    assert handling_order(scene, data) == [1, 0]
    alone = build_scene([a], [X_a])
    assert handling_order(alone, alone.make_data()) == [0]


def _rigid_failures_script():
    path = Path(__file__).parents[1] / "scripts" / "rigid_failures.py"
    spec = importlib.util.spec_from_file_location("rigid_failures", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rows_count_the_grasps_tried(ik):
    """A plan that works at once has tried one grasp; a rigid object that fails in planning has
    considered every grasp of every admissible edge in each attempt, one failure per grasp in
    the detail of its last attempt, each of which ``scripts/rigid_failures.py`` can name, and
    has tried (solved the path of) those the batched screen let through, in each pass."""
    placed = sample_scene(list(OBJECT_KINDS), scene_rng(0, 0))  # the demo's scene
    slip, rigid = (_rows(run_scene(placed, mode=m, ik=ik)) for m in ("slip", "rigid"))
    assert all(r["success"] and r["grasps_tried"] >= 1 for r in slip)
    failed = [r for r in rigid if r["failure"] == "ik"]
    assert failed
    cause = _rigid_failures_script().cause
    for r in failed:
        per_grasp = [d for d in r["detail"].split("; ") if d.startswith("edge ")]
        # Retried after a neighbour moved, from the same pose: the same family each time; a
        # grasp screened out in the batched reachability check (no IK solution at its pregrasp
        # or along its pivot) has no path solved and is not counted as tried.
        solved = [d for d in per_grasp if "at the pregrasp or along the pivot" not in d]
        # The grid search solves each screened grasp's path twice, locally and over the grid
        # (the detail gives the second pass's verdicts).
        passes = 2 if ik.path_search == "grid" else 1
        assert r["grasps_tried"] == r["attempts"] * passes * len(solved)
        assert len(per_grasp) > 1
        assert "other" not in {cause(d) for d in per_grasp}
