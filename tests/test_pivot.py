"""Pivot planning and one-object rollouts (rigid grasp, and the bottle with slippage)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import reorient.planning.pivot as pivot_module
from reorient.geometry.edges import GRASP_MARGIN, GRIPPER_MAX_OPENING
from reorient.geometry.objects import (
    ObjectSpec,
    bottle_mesh,
    lowest_point_height,
    object_box,
    resting_pose_on_table,
)
from reorient.geometry.screw import time_scaling
from reorient.planning.analytic_ik import branch_of
from reorient.planning.grasp import GraspError, finger_opening, grasp_candidates
from reorient.planning.ik import PandaIK
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import (
    RIGID_MAX_END_PITCH,
    RIGID_MAX_PITCH,
    RIGID_PITCH_STEP,
    SLIP_PRESS_DEPTH,
    PlanningFailure,
    plan_pivot,
    rigid_grasp_family,
    rigid_pitches,
    slip_press,
)
from reorient.rollout.controller import Controller, settle
from reorient.rollout.episode import run_scene
from reorient.rollout.judge import FAILURE_REASONS, tilt_deg
from reorient.sim.panda import FINGER_OPEN, HOME_Q
from reorient.sim.sampling import PlacedObject, lying_pose, sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z, build_scene

CUBOID = ObjectSpec.cuboid(0.05, 0.06, 0.16)
BOTTLE = ObjectSpec.bottle()


@pytest.fixture(scope="module")
def ik():
    return PandaIK()


@pytest.fixture(scope="module")
def plan(ik):
    return plan_pivot(CUBOID, lying_pose(CUBOID, 30, [0.5, 0.1]), 0, ik, HOME_Q, TABLE_Z)


def test_rigid_pivot_turns_object_and_hand_about_the_edge(plan):
    # Independent of how the plan is built: the box edge the object pivots about stays where it
    # is, every planned displacement is a pure rotation about that edge (a constant screw with
    # pitch 0), the angle grows monotonically to theta, and the box ends standing on the table.
    s = plan.screw
    box0 = object_box(CUBOID, plan.X_WO_start)
    ends = box0.edges[s.edge_index]  # (2, 3) world end points of the pivot edge
    angles = []
    for X_WO in plan.X_WO_path:
        D = X_WO @ np.linalg.inv(plan.X_WO_start)
        np.testing.assert_allclose(ends @ D[:3, :3].T + D[:3, 3], ends, atol=1e-9)
        rotvec = Rotation.from_matrix(D[:3, :3]).as_rotvec()
        angle = float(np.linalg.norm(rotvec))
        if angle > 1e-6:
            assert abs(abs(rotvec @ s.u) / angle - 1.0) < 1e-9  # about the edge direction
        angles.append(angle)
    assert np.all(np.diff(angles) >= -1e-12)
    assert angles[0] == pytest.approx(0.0, abs=1e-12) and angles[-1] == pytest.approx(s.theta)
    box1 = object_box(CUBOID, plan.X_WO_goal)
    assert box1.vertices[:, 2].min() == pytest.approx(TABLE_Z, abs=1e-9)
    assert abs(abs(plan.X_WO_goal[2, 2]) - 1.0) < 1e-9  # the longest axis ends vertical

    # The hand turns with the object by theta about the edge: its distance to the edge line is
    # kept, and its approach axis turns by theta.
    def to_axis(p: np.ndarray) -> float:
        v = p - s.point
        return float(np.linalg.norm(v - (v @ s.u) * s.u))

    G0, G1 = plan.X_WG_path[0], plan.X_WG_path[-1]
    assert to_axis(G1[:3, 3]) == pytest.approx(to_axis(G0[:3, 3]), abs=1e-9)
    turn = np.arccos(np.clip(G0[:3, 2] @ G1[:3, 2], -1.0, 1.0))
    assert turn == pytest.approx(s.theta, abs=1e-6)


def test_grasp_closes_along_the_edge_on_the_far_side(plan):
    g, s = plan.grasp, plan.screw
    assert abs(abs(g.X_WG[:3, 1] @ s.u) - 1.0) < 1e-9  # closing axis along the edge
    # Fingers down, pitched about the closing axis by one of the rigid family's pitches (the
    # first when the first grasp worked: toward the edge by half the pivot).
    pitch = np.arccos(np.clip(-g.X_WG[2, 2], -1.0, 1.0))
    family = np.abs(rigid_pitches(s.theta))
    assert np.min(np.abs(family - pitch)) < 1e-6
    if plan.grasps_tried == 1:
        assert pitch == pytest.approx(0.5 * s.theta)
    # The grasp is on the side of the centre opposite the edge.
    c = plan.X_WO_start[:3, 3]
    assert (g.X_WG[:3, 3] - c) @ (c - s.point) > 0
    assert g.width < GRIPPER_MAX_OPENING


def test_pivot_ik_tracks_every_waypoint(plan, ik):
    assert plan.pivot_ik.success
    assert np.all(plan.pivot_ik.position_error < 1e-3)
    assert np.all(plan.pivot_ik.manipulability > 0)
    for q, X in zip(plan.pivot_ik.q[::10], plan.X_WG_path[::10], strict=True):
        np.testing.assert_allclose(ik.fk(q)[:3, 3], X[:3, 3], atol=1e-3)


def test_bad_choices_raise_clear_errors(ik):
    X = lying_pose(CUBOID, 30, [0.5, 0.1])
    with pytest.raises(ValueError, match="valid modes"):
        plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z, mode="magic")
    with pytest.raises(ValueError, match=r"0\.\.11"):
        plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z, edge=12)
    with pytest.raises(ValueError, match="admissible edges"):
        plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z, edge=11)  # a top edge


def test_too_wide_object_has_no_grasp():
    from reorient.geometry.edges import ground_edges, pivot_screw

    wide = ObjectSpec.cuboid(0.09, 0.095, 0.2)
    X = lying_pose(wide, 0, [0.5, 0.0])
    box = object_box(wide, X)
    across = [i for i in ground_edges(box, TABLE_Z) if box.edge_axis[i] == 0]  # 9 cm edges
    screw = pivot_screw(box, across[0], wide.upright_axes_W(X), TABLE_Z)
    with pytest.raises(GraspError, match="exceeds the opening"):
        grasp_candidates(box, screw, X, TABLE_Z)


def test_unreachable_object_is_a_labelled_failure(ik):
    with pytest.raises(PlanningFailure) as err:
        plan_pivot(CUBOID, lying_pose(CUBOID, 0, [1.3, 0.0]), 0, ik, HOME_Q, TABLE_Z)
    assert err.value.reason in FAILURE_REASONS


def test_lying_bottle_has_a_box_on_the_table():
    bottle = ObjectSpec.bottle()
    X = resting_pose_on_table(
        bottle, Rotation.from_euler("x", 90, degrees=True).as_matrix(), [0.5, 0], TABLE_Z
    )
    box = object_box(bottle, X)
    assert abs(box.vertices[:, 2].min() - TABLE_Z) < 1e-3
    from reorient.geometry.edges import candidate_edges

    (only,) = candidate_edges(box, bottle.upright_axes_W(X), TABLE_Z)
    # The admissible edge is at the bottom end: pivoting about it turns the cap (+z) up.
    assert (only.point - X[:3, 3]) @ X[:3, 2] < 0


def test_rigid_rollout_stands_a_cuboid_up(ik):
    result = run_scene([PlacedObject(CUBOID, lying_pose(CUBOID, 30, [0.5, 0.1]))], "rigid", ik=ik)
    (obj,) = result.objects
    assert obj.metrics.success, obj.detail
    assert obj.metrics.tilt_deg < 1.0
    assert obj.metrics.position_error_m < 0.01
    assert obj.extras["edge_slide_m"] < 0.01


def test_rollout_failure_does_not_raise(ik):
    far = PlacedObject(CUBOID, lying_pose(CUBOID, 0, [1.0, 0.0]))
    (obj,) = run_scene([far], "rigid", ik=ik).objects
    assert not obj.metrics.success
    assert obj.metrics.failure in FAILURE_REASONS and obj.detail


def test_slip_plan_rolls_the_bottle_on_its_rim(ik):
    X = lying_pose(BOTTLE, 30, [0.5, 0.1])
    plan = plan_pivot(BOTTLE, X, 0, ik, HOME_Q, TABLE_Z, mode="slip")
    assert plan.screw.rolling is not None
    pts = np.asarray(bottle_mesh().vertices)
    low = [np.min(pts @ Xo[2, :3] + Xo[2, 3]) for Xo in plan.X_WO_path]
    np.testing.assert_allclose(low, low[0], atol=1e-9)  # the rim stays on the table
    np.testing.assert_allclose(plan.X_WO_path[-1], plan.X_WO_goal, atol=1e-9)  # roll = screw
    assert tilt_deg(BOTTLE, plan.X_WO_goal) < 0.5  # the goal stands cap up on the table
    assert lowest_point_height(BOTTLE, plan.X_WO_goal, TABLE_Z) == pytest.approx(0.0, abs=1e-6)
    p_O = np.append(plan.grasp.X_OG[:3, 3], 1.0)
    s = time_scaling(np.linspace(0.0, 1.0, len(plan.X_WG_path)), plan.timing)
    press = slip_press(s, plan.screw.theta)
    for X_WO, X_WG, dz in zip(plan.X_WO_path, plan.X_WG_path, press, strict=True):
        # The grasp point on the object, pressed straight down by at most SLIP_PRESS_DEPTH.
        np.testing.assert_allclose(X_WG[:3, 3] + [0, 0, dz], (X_WO @ p_O)[:3], atol=1e-9)
        assert 0.0 <= dz <= SLIP_PRESS_DEPTH
        np.testing.assert_allclose(X_WG[:3, :3], plan.grasp.X_WG[:3, :3])  # hand orientation


def test_slip_rollout_stands_the_bottle_where_planned(ik):
    """``lying_pose`` balances the bottle on a side, from which it rolls onto its resting side
    after the scene has settled; it is planned once at rest and rolls on its rim as planned."""
    placed = PlacedObject(BOTTLE, lying_pose(BOTTLE, 30, [0.5, 0.1]))
    (obj,) = run_scene([placed], "slip", ik=ik).objects
    assert obj.metrics.success, obj.detail
    assert obj.metrics.position_error_m < 0.003
    assert obj.metrics.yaw_error_deg < 1.0
    assert obj.extras["edge_slide_m"] < 0.005


def test_rigid_family_splits_the_wrist_turn_first():
    """The rigid grasps' pitches: multiples of the step within the limits at both ends of the
    pivot, the one toward the edge by half the pivot first, then by distance from it."""
    for deg in (90.0, 60.0, 120.0):
        theta = np.radians(deg)
        p = np.array(rigid_pitches(theta))
        assert p[0] == pytest.approx(-0.5 * theta, abs=np.radians(7.5))
        assert np.all(np.diff(np.abs(p + 0.5 * theta)) >= -1e-12)
        steps = p / RIGID_PITCH_STEP
        np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
        assert np.all(np.abs(p) <= RIGID_MAX_PITCH + 1e-9)
        assert np.all(np.abs(p + theta) <= RIGID_MAX_END_PITCH + 1e-9)
    assert rigid_grasp_family(np.pi / 2, 0.002)[1] == (0.0,)  # a round object's 3 mm
    assert rigid_grasp_family(np.pi / 2, 0.02) == (rigid_pitches(np.pi / 2), (0.0, 0.02))


def test_a_slow_rigid_plan_starts_a_search_for_a_faster_one(ik, monkeypatch):
    """A rigid plan stretched by its joints' speed limits is kept only after the next
    ``RIGID_SLOW_SEARCH`` grasps were tried for a faster one; the fastest is kept. Counting no
    plan slow gives the first feasible grasp, counting every plan slow the search from it."""
    X = lying_pose(CUBOID, 30, [0.5, 0.1])
    monkeypatch.setattr(pivot_module, "RIGID_SLOW_PIVOT", np.inf)
    first = plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z)
    monkeypatch.setattr(pivot_module, "RIGID_SLOW_PIVOT", 0.0)
    searched = plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z)
    assert searched.grasps_tried == first.grasps_tried + pivot_module.RIGID_SLOW_SEARCH
    assert searched.duration <= first.duration


def test_the_candidates_collected_are_every_grasp_considered_and_change_no_plan(ik, monkeypatch):
    """``plan_pivot(candidates=...)`` logs each grasp with its verdict; the plan is the same as
    without, its grasp the one entry marked chosen. In the rigid search for a faster plan the
    slow pivots never finished are logged as such."""
    X = lying_pose(CUBOID, 30, [0.5, 0.1])
    monkeypatch.setattr(pivot_module, "RIGID_SLOW_PIVOT", 0.0)  # every rigid plan counts slow
    plain = plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z)
    log: list[pivot_module.Candidate] = []
    logged = plan_pivot(CUBOID, X, 0, ik, HOME_Q, TABLE_Z, candidates=log)
    np.testing.assert_array_equal(plain.pivot_ik.q, logged.pivot_ik.q)
    (chosen,) = [c for c in log if c.chosen]
    assert chosen.verdict == "feasible" and chosen.edge == logged.screw.edge_index
    assert chosen.duration_s == pytest.approx(logged.duration)
    assert chosen.width_m == pytest.approx(logged.grasp.width)
    assert branch_of(chosen.q_grasp) >= 0  # its grasp configuration is on an arm branch
    assert chosen.height_m > 0.0 and 0.0 <= chosen.pitch_deg <= 180.0
    tried = [c for c in log if c.verdict != "screened"]
    assert len(tried) == logged.grasps_tried  # every grasp whose path was solved, once
    assert {c.verdict for c in log} <= {"feasible", "not_finished", "screened", *FAILURE_REASONS}
    assert all(c.duration_s is not None for c in log if c.verdict in ("feasible", "not_finished"))


def test_the_grid_search_plans_a_rigid_pivot_the_local_search_misses():
    """The study's scene 8 cuboid, alone on the table: no grasp of the rigid family plans with
    the warm-started local solver; the second pass over the analytic IK grid finds one, whose
    path reproduces its tcp poses and keeps the margin from every joint limit."""
    placed = sample_scene(["cuboid", "cylinder", "bottle"], scene_rng(0, 8))[0]
    scene = build_scene([placed.spec], [placed.X_WO], slip=False)
    data = scene.make_data()
    settle(scene, data)
    X_WO, checker = scene.object_pose(data, 0), CollisionChecker(scene, data)
    args = (scene.objects[0], X_WO, 0)
    kwargs = {"mode": "rigid", "checker": checker}
    with pytest.raises(PlanningFailure) as local:
        plan_pivot(*args, PandaIK(path_search="local"), HOME_Q, scene.table_z, **kwargs)
    grid_ik = PandaIK(path_search="grid")
    plan = plan_pivot(*args, grid_ik, HOME_Q, scene.table_z, **kwargs)
    assert local.value.reason == "ik" and plan.grasps_tried >= 1
    q = plan.pivot_ik.q
    X = np.array([grid_ik.fk(qk) for qk in q])
    np.testing.assert_allclose(X[:, :3, 3], plan.X_WG_path[:, :3, 3], atol=2e-4)
    assert all(grid_ik.clear_of_limits(qk) for qk in q)


def test_the_fingers_open_only_as_wide_as_the_grasp_needs():
    assert finger_opening(0.05) == pytest.approx(0.5 * (0.05 + GRASP_MARGIN))
    assert finger_opening(0.075) == FINGER_OPEN  # at most the full stroke
    assert finger_opening(0.05, None) == FINGER_OPEN
    with pytest.raises(ValueError, match=r"the opening's margin must be >= 0 m"):
        finger_opening(0.05, -0.001)


def test_the_descent_is_checked_at_the_plans_opening_which_clears_a_neighbour():
    """A neighbour lying 24 mm beside the grasped end: the fully open fingers' hull (the finger
    widens up to 26 mm beyond its pad toward the knuckle) meets it on the way down; fingers
    open only to the grasp's width plus the margin pass it, and the plan says how far."""
    held, beside = ObjectSpec.cuboid(0.03, 0.04, 0.16), ObjectSpec.cuboid(0.04, 0.03, 0.12)
    poses = [lying_pose(held, 0, [0.5, 0.0]), lying_pose(beside, 0, [0.5 + 0.035 + 0.024, 0.0])]
    scene = build_scene([held, beside], poses, slip=True)
    data = scene.make_data()
    settle(scene, data)
    ik = PandaIK()
    args = (held, scene.object_pose(data, 0), 0, ik, HOME_Q, scene.table_z)
    kwargs = {"mode": "slip", "checker": CollisionChecker(scene, data)}
    with pytest.raises(PlanningFailure, match=r"descent collides .*object_1") as wide:
        plan_pivot(*args, **kwargs, opening_margin=None)
    plan = plan_pivot(*args, **kwargs)
    assert wide.value.reason == "plan"
    assert plan.opening == pytest.approx(finger_opening(plan.grasp.width))
    assert plan.opening < FINGER_OPEN
    with pytest.raises(ValueError, match=r"the opening's margin must be >= 0 m"):
        plan_pivot(*args, **kwargs, opening_margin=-0.01)


def test_the_gripper_opens_to_a_commanded_opening():
    scene = build_scene([CUBOID], [lying_pose(CUBOID, 0, [0.5, 0.1])])
    data = scene.make_data()
    ctrl = Controller(scene, data)
    assert ctrl.commanded_opening() == pytest.approx(FINGER_OPEN)  # open at the start
    for opening in (0.03, 0.02, 0.035):  # narrowed, then opened again
        ctrl.gripper(close=False, opening=opening)
        ctrl.hold(0.5)
        assert ctrl.commanded_opening() == pytest.approx(opening)
        assert 0.5 * ctrl.finger_opening() == pytest.approx(opening, abs=2e-4)
