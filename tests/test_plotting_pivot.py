"""Drawings of pivots and of the rigid-vs-slip comparison: each draws on an Agg figure and the test
checks what was drawn (and the small read-outs the drawings need). conftest.py selects Agg."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from scipy.spatial.transform import Rotation

from reorient.evaluation.compare import compare_modes, paired_rows, scene_objects
from reorient.geometry.objects import ObjectSpec, object_mesh
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import plan_pivot
from reorient.rollout.controller import Trace
from reorient.rollout.judge import TrialMetrics
from reorient.rollout.results import ObjectResult
from reorient.sim.panda import HOME_Q, SLIP_JOINTS, panda_spec
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import TABLE_Z
from reorient.viz.edges import draw_object
from reorient.viz.pivot import (
    draw_frame,
    draw_gripper,
    draw_pivot_plan,
    metrics_table,
    plot_xyz,
    view_along_axis,
)
from reorient.viz.slip import (
    draw_gripper_joints,
    draw_outcome_top_view,
    draw_pivot_section,
    joint_table,
    outcome,
    plot_mode_bars,
    plot_mode_distributions,
    plot_paired_scatter,
    plot_path_profiles,
    plot_rotations,
    rotation_about_axis_deg,
    rotation_angle_deg,
)

CUBOID = ObjectSpec.cuboid(0.05, 0.06, 0.16)


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


@pytest.fixture
def ax3d():
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    yield ax
    plt.close(fig)


@pytest.fixture(scope="module")
def plans():
    ik = PandaIK()
    X_WO = lying_pose(CUBOID, 60, [0.5, 0.1])
    return {m: plan_pivot(CUBOID, X_WO, 0, ik, HOME_Q, TABLE_Z, mode=m) for m in ("rigid", "slip")}


def test_draw_frame_and_gripper(ax3d):
    X = np.eye(4)
    X[:3, 3] = [0.1, 0.2, 0.3]
    draw_frame(ax3d, X, scale=0.05, label="G")
    assert len(ax3d.collections) == 3  # one arrow per axis
    assert [t.get_text() for t in ax3d.texts] == [" G"]
    draw_gripper(ax3d, X, width=0.04)
    lines = ax3d.get_lines()
    assert len(lines) == 4  # two fingers, palm, wrist stub
    # The fingers end at the tcp, half the width plus the pad offset out along y_G.
    ends = sorted(float(line.get_data_3d()[1][1]) for line in lines[:2])
    np.testing.assert_allclose(ends, [0.2 - 0.028, 0.2 + 0.028])


def test_view_along_axis_points_the_camera(ax3d):
    view_along_axis(ax3d, [0.0, 1.0, 0.0], off_deg=10.0, elev=5.0)
    assert ax3d.azim == pytest.approx(100.0) and ax3d.elev == pytest.approx(5.0)


def test_rotation_angles():
    R = Rotation.from_rotvec(np.outer(np.radians([0, 30, 90]), [0, 0, 1])).as_matrix()
    np.testing.assert_allclose(rotation_about_axis_deg(R, [0, 0, 1]), [0, 30, 90], atol=1e-9)
    np.testing.assert_allclose(rotation_about_axis_deg(R, [0, 0, -1]), [0, -30, -90], atol=1e-9)
    np.testing.assert_allclose(rotation_about_axis_deg(R, [1, 0, 0]), 0.0, atol=1e-9)
    np.testing.assert_allclose(rotation_angle_deg(R), [0, 30, 90], atol=1e-9)


@pytest.mark.parametrize("mode", ["rigid", "slip"])
def test_planned_poses_at_matches_the_plan_at_both_ends(plans, mode):
    plan = plans[mode]
    t = np.linspace(3.0, 3.0 + plan.duration, 50)
    X_WG, X_WO = plan.planned_poses_at(t)
    np.testing.assert_allclose(X_WG[0], plan.X_WG_path[0], atol=1e-12)
    np.testing.assert_allclose(X_WG[-1], plan.X_WG_path[-1], atol=1e-9)  # slip: hand not turned
    np.testing.assert_allclose(X_WO[-1], plan.X_WO_goal, atol=1e-9)


def test_plot_rotations_of_a_synthetic_slip_trace(ax, plans):
    plan = plans["slip"]
    t = np.linspace(0.0, plan.duration, 40)
    _, X_WO = plan.planned_poses_at(t)
    X_WG = np.repeat(plan.X_WG_path[:1], len(t), axis=0)  # the hand keeps its orientation
    trace = Trace(list(t), list(X_WG), list(X_WO))
    c = plot_rotations(ax, plan, trace)
    assert len(ax.get_lines()) == 5
    assert abs(c["object_actual"][-1]) == pytest.approx(90.0, abs=1e-6)
    np.testing.assert_allclose(c["hand_actual"], 0.0, atol=1e-9)
    np.testing.assert_allclose(c["in_hand"], c["object_planned"], atol=1e-9)


def test_plot_xyz_and_metrics_table():
    fig, axes = plt.subplots(1, 3)
    P = np.zeros((5, 3))
    plot_xyz(axes, np.arange(5), P, P + 0.001, "tcp")
    assert all(len(a.get_lines()) == 2 for a in axes)
    assert axes[2].get_title() == "tcp z"
    plt.close(fig)
    m = TrialMetrics(True, "", 0.5, 0.002, 1.0, 97.0, 0.0, 0.0, 0.0)
    res = ObjectResult(
        0, "cuboid", "cuboid 0.05x0.06x0.16", "slip", np.eye(4), m, edge=2, theta_deg=90.0
    )
    lines = metrics_table([res]).splitlines()
    assert len(lines) == 3 and lines[2].split() == [
        "cuboid", "0.05x0.06x0.16", "2", "90.0", "True", "-", "0.50", "2.0", "1.00", "97.0"
    ]  # fmt: skip


def test_draw_pivot_plan_and_section(ax3d, ax, plans):
    plan = plans["rigid"]
    draw_pivot_plan(ax3d, CUBOID, plan, n_snapshots=3)
    labels = [line.get_label() for line in ax3d.get_lines()]
    assert "tcp path $p_{WG}(s)$" in labels
    draw_pivot_section(ax, CUBOID, plan, n_snapshots=3)
    tcp = next(line for line in ax.get_lines() if line.get_label() == "tcp path")
    x, z = tcp.get_data()
    # The tcp starts at the grasp height and moves on a circle about the edge (at the origin).
    assert z[0] == pytest.approx(1e3 * plan.X_WG_path[0, 2, 3], abs=1e-6)
    radius = np.hypot(x, z - 1e3 * plan.screw.point[2])
    np.testing.assert_allclose(radius, radius[0], rtol=1e-6)


def test_path_profiles_show_the_wrist_turning_only_in_rigid_mode(plans):
    fig, axes = plt.subplots(1, 3)
    prof = plot_path_profiles(axes, plans)
    assert prof["rigid"]["hand_rotation"][-1] == pytest.approx(90.0, abs=0.5)
    np.testing.assert_allclose(prof["slip"]["hand_rotation"], 0.0, atol=1e-6)
    for c in prof.values():
        assert np.all(c["hand_low"] < c["tcp"]) and np.all(c["hand_low"] > 0.0)
    assert len(axes[0].get_lines()) == 4
    plt.close(fig)


def test_joint_table_and_the_drawn_gripper_joints():
    model = panda_spec(slip=True).compile()
    table = joint_table(model, [*SLIP_JOINTS, "finger_joint1", "joint7"])
    lines = table.splitlines()
    assert len(lines) == 6
    for line in lines[1:4]:
        assert line.endswith("passive") and "1e-04" in line
    assert lines[4].endswith("actuator8 (split)") and lines[5].endswith("actuator7")
    assert "(0.0, 0.0, 103.4)" in lines[3]  # the virtual joint sits at the tcp
    fig, axes = plt.subplots(1, 2)
    joints = draw_gripper_joints(axes, model, finger_opening=0.02)
    for name in SLIP_JOINTS:
        anchor, axis = joints[name]
        assert abs(abs(axis[1]) - 1.0) < 1e-9  # along the closing axis y_H
        assert abs(anchor[0]) < 1e-9 and abs(anchor[2] - 0.1034) < 2e-3
    assert (
        joints["left_finger_pad_hinge"][0][1]
        > 0.02
        > -0.02
        > joints["right_finger_pad_hinge"][0][1]
    )
    for a in axes:
        assert len(a.patches) == 13  # hand mesh, and per finger its mesh and five pads
        assert a.yaxis_inverted()
    assert len(axes[0].texts) == 3  # an arrow per hinge axis in the front view, none in the side
    assert not axes[1].texts
    plt.close(fig)


def _row(mode, scene, index, kind, success, failure="", **extras):
    r = {"mode": mode, "scene": scene, "seed": 0, "object_index": index, "object": kind,
         "success": success, "failure": failure, **extras}  # fmt: skip
    return r


@pytest.fixture
def pairs():
    rows = [
        _row("rigid", 0, 0, "cuboid", True, hand_clearance_end_m=0.1, wrist_rotation_deg=80.0),
        _row("rigid", 0, 1, "cylinder", False, "ik"),
        _row("slip", 0, 0, "cuboid", True, hand_clearance_end_m=0.12, wrist_rotation_deg=10.0),
        _row("slip", 0, 1, "cylinder", True, hand_clearance_end_m=0.13, wrist_rotation_deg=12.0),
    ]
    return paired_rows(rows), compare_modes(rows)


def test_comparison_bars(ax, pairs):
    _, cmp = pairs
    plot_mode_bars(ax, cmp, "success")
    heights = [p.get_height() for p in ax.patches]
    assert heights == [100.0, 0.0, 100.0, 100.0]  # rigid cuboid, cylinder; slip cuboid, cylinder
    with pytest.raises(ValueError, match="quantity"):
        plot_mode_bars(ax, cmp, "speed")


def test_distributions_and_paired_scatter(ax, pairs):
    p, _ = pairs
    plot_mode_distributions(ax, p, "wrist_rotation_deg", 1.0, "[deg]")
    points = [c for c in ax.collections if len(c.get_offsets())]
    assert sorted(len(c.get_offsets()) for c in points) == [1, 1, 1]  # rigid cylinder: none
    fig, ax2 = plt.subplots()
    assert plot_paired_scatter(ax2, p, "hand_clearance_end_m", 1e3, "[mm]") == 1
    np.testing.assert_allclose(ax2.collections[0].get_offsets(), [[100.0, 120.0]])
    plt.close(fig)


def test_outcome_top_view(ax, pairs):
    p, _ = pairs
    assert [outcome(x) for x in p] == ["both", "only slip"]
    objects = scene_objects([a for a, _ in p])
    counts = draw_outcome_top_view(ax, p, objects)
    assert counts == {"both": 1, "only slip": 1, "only rigid": 0, "neither": 0}
    assert [t.get_text() for t in ax.texts] == ["0/1"]
    assert draw_outcome_top_view(ax, p, objects, kind="cuboid")["only slip"] == 0


def test_a_scan_is_drawn_as_a_solid_of_its_mesh():
    fig = plt.figure()
    for spec in (ObjectSpec.bottle(), ObjectSpec.scan("sugar_box")):
        ax = fig.add_subplot(projection="3d")
        draw_object(ax, spec, np.eye(4))
        fig.canvas.draw()  # a 3-D collection has its 2-D paths once projected
        (solid,) = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
        assert len(solid.get_paths()) == len(object_mesh(spec.kind).faces)  # every face, filled
    plt.close(fig)
