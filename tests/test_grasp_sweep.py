"""Slip grasps keep a turning object off the palm: raised toward the top face when the object is
tall, left at mid-height when it is flat, and checked along the planned pivot."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.edges import choose_pivot_edge
from reorient.geometry.mesh_object import GRASP_PAD_DEPTH
from reorient.geometry.objects import ObjectSpec, object_box, resting_pose_on_table
from reorient.planning.grasp import (
    SWEEP_MARGIN,
    SWEEP_RAISE_STEP,
    grasp_candidates,
    profile_points,
    sweep_clearance,
)
from reorient.planning.ik import PandaIK, seeds_toward
from reorient.planning.motion import CollisionChecker
from reorient.planning.pivot import (
    PIVOT_WAYPOINTS,
    max_grasp_raise,
    object_path,
    plan_pivot,
    slip_tcp_path,
)
from reorient.sim.panda import HOME_Q, palm_extent
from reorient.sim.scene import TABLE_Z, build_scene

#: 90 degrees about x: body y ends vertical (the lying height), body z along world -y.
LYING = Rotation.from_euler("x", 90, degrees=True).as_matrix()
#: Width 50 mm along the pivot edge, lying height 100 mm, length 250 mm: at mid-height its top
#: face is 50 mm above the tcp, past the palm (37 mm).
TALL = ObjectSpec.cuboid(0.05, 0.10, 0.25)
#: The same with a lying height of 40 mm: its top face is 20 mm above a mid-height tcp.
FLAT = ObjectSpec.cuboid(0.05, 0.04, 0.25)


def _pose(spec: ObjectSpec) -> np.ndarray:
    return resting_pose_on_table(spec, LYING, [0.5, 0.1], TABLE_Z)


def _setup(spec: ObjectSpec):
    X_WO = _pose(spec)
    box = object_box(spec, X_WO)
    screw = choose_pivot_edge(box, spec.upright_axes_W(X_WO), TABLE_Z)
    return X_WO, box, screw


def _straight_down(grasps):
    """The grasps with the fingers pointing straight down (the planner may also offer the hand
    pitched about the closing axis), ``closing_sign`` +1 first."""
    down = [g for g in grasps if g.X_WG[:3, 2] @ [0.0, 0.0, -1.0] > 1.0 - 1e-9]
    assert [g.closing_sign for g in down] == [1, -1]
    return down


@pytest.fixture(scope="module")
def ik():
    return PandaIK()


@pytest.fixture(scope="module")
def tall_scene():
    scene = build_scene([TALL], [_pose(TALL)], slip=True)
    return scene, CollisionChecker(scene, scene.make_data())


def test_lying_poses_have_body_y_vertical():
    for spec, height in ((TALL, 0.10), (FLAT, 0.04)):
        X_WO = _pose(spec)
        np.testing.assert_allclose(X_WO[:3, 1], [0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(X_WO[:3, 2], [0.0, -1.0, 0.0], atol=1e-12)
        assert X_WO[2, 3] == pytest.approx(TABLE_Z + 0.5 * height)


def test_tall_box_slip_grasp_is_raised_until_its_sweep_clears_the_palm():
    X_WO, box, screw = _setup(TALL)
    pts = profile_points(box)  # the points grasp_candidates sweeps
    assert abs(screw.u @ X_WO[:3, 0]) == pytest.approx(1.0)  # the edge runs along the width
    assert screw.grasp_width == pytest.approx(0.05)
    plain = _straight_down(grasp_candidates(box, screw, X_WO, TABLE_Z, turn_in_hand=0.0))
    gap, _ = palm_extent()
    for g in plain:  # mid-height: the top face is 50 mm above the tcp, the palm 37 mm
        assert g.X_WG[2, 3] == pytest.approx(TABLE_Z + 0.05)
        assert sweep_clearance(pts, g.X_WG, screw.u, screw.theta) < -0.01
        # Already before turning: the top face is above the palm.
        assert sweep_clearance(pts, g.X_WG, screw.u, 0.0) == pytest.approx(gap - 0.05, abs=1e-3)

    max_raise = max_grasp_raise(TALL, box)
    assert max_raise == pytest.approx(0.05 - GRASP_PAD_DEPTH)
    slip = _straight_down(
        grasp_candidates(box, screw, X_WO, TABLE_Z, turn_in_hand=screw.theta, max_raise=max_raise)
    )
    for g, p in zip(slip, plain, strict=True):
        raised = g.X_WG[:3, 3] - p.X_WG[:3, 3]
        # Straight up, toward the top face (the thickness axis is world z here), within reach.
        np.testing.assert_allclose(raised[:2], 0.0, atol=1e-12)
        assert 0.0 < raised[2] <= max_raise + 1e-9
        assert g.X_WG[2, 3] <= TABLE_Z + 0.10 - GRASP_PAD_DEPTH + 1e-9  # pads stay on the object
        np.testing.assert_allclose(g.X_WG[:3, :3], p.X_WG[:3, :3], atol=1e-12)
        assert sweep_clearance(pts, g.X_WG, screw.u, screw.theta) >= SWEEP_MARGIN
        # The smallest raise that clears: one step lower does not.
        lower = g.X_WG.copy()
        lower[2, 3] -= SWEEP_RAISE_STEP
        assert sweep_clearance(pts, lower, screw.u, screw.theta) < SWEEP_MARGIN


def test_flat_box_slip_grasp_stays_at_mid_height():
    X_WO, box, screw = _setup(FLAT)
    pts = profile_points(box)
    plain = _straight_down(grasp_candidates(box, screw, X_WO, TABLE_Z, turn_in_hand=0.0))
    max_raise = max_grasp_raise(FLAT, box)
    assert max_raise == pytest.approx(0.02 - GRASP_PAD_DEPTH)  # a raise was allowed
    slip = _straight_down(
        grasp_candidates(box, screw, X_WO, TABLE_Z, turn_in_hand=screw.theta, max_raise=max_raise)
    )
    for g, p in zip(slip, plain, strict=True):
        np.testing.assert_allclose(g.X_WG, p.X_WG, atol=1e-12)
        assert g.X_WG[2, 3] == pytest.approx(TABLE_Z + 0.02)  # mid-height
        assert sweep_clearance(pts, g.X_WG, screw.u, screw.theta) >= SWEEP_MARGIN


def _held_contacts(checker, q_path, width, X_WO_path):
    return [
        checker.held_object_contacts(q, 0.5 * width, 0, X)
        for q, X in zip(q_path, X_WO_path, strict=True)
    ]


def test_slip_plan_of_the_tall_box_uses_the_raised_grasp_and_keeps_off_the_palm(ik, tall_scene):
    _, checker = tall_scene
    X_WO, box, screw = _setup(TALL)
    plan = plan_pivot(TALL, X_WO, 0, ik, HOME_Q, TABLE_Z, mode="slip", checker=checker)
    assert plan.screw.edge_index == screw.edge_index
    raised = grasp_candidates(
        box, screw, X_WO, TABLE_Z, turn_in_hand=screw.theta, max_raise=max_grasp_raise(TALL, box)
    )
    # The candidate the plan took (same hand orientation): its position is the raised one.
    (same,) = [g for g in raised if np.allclose(g.X_WG[:3, :3], plan.grasp.X_WG[:3, :3])]
    np.testing.assert_allclose(plan.grasp.X_WG, same.X_WG, atol=1e-12)
    assert plan.grasp.X_WG[2, 3] > TABLE_Z + 0.05 + 0.01  # well above mid-height
    assert len(plan.pivot_ik.q) == len(plan.X_WO_path) == PIVOT_WAYPOINTS
    assert not any(_held_contacts(checker, plan.pivot_ik.q, plan.grasp.width, plan.X_WO_path))

    # The plain mid-height grasp along the same slip path: the object hits the palm.
    mid = _straight_down(grasp_candidates(box, screw, X_WO, TABLE_Z, turn_in_hand=0.0))[0]
    assert mid.X_WG[2, 3] == pytest.approx(TABLE_Z + 0.05)
    start = ik.solve_with_seeds(
        mid.X_WG, [HOME_Q, *seeds_toward(mid.X_WG[:3, 3], ik.lower, ik.upper)]
    )
    assert start.success
    path = ik.solve_path(
        slip_tcp_path(screw, mid.X_WG, PIVOT_WAYPOINTS, plan.timing), start.q, manipulability=False
    )
    assert path.success
    X_WO_path = object_path(screw, X_WO, PIVOT_WAYPOINTS, plan.timing)
    hits = _held_contacts(checker, path.q, mid.width, X_WO_path)
    palm = [k for k, bad in enumerate(hits) if any(b.startswith("hand/") for _, b in bad)]
    assert palm, hits
    assert palm[0] == 0  # from the grasp on: the top face is above the palm
    # Only palm contacts: the pads may touch the held object, and the table is not penetrated.
    assert all(b.startswith("hand/") for bad in hits for _, b in bad)
