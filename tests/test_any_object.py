"""The YCB scans as object kinds: specs, scenes, initial poses from their resting poses, and
rollouts planned through their pivot graphs (one pivot, two, none when unreachable)."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient import assets
from reorient.evaluation.stats import summarize
from reorient.geometry.edges import choose_pivot_edge
from reorient.geometry.mesh_object import ROUND_GRASP_RAISE, ycb_object
from reorient.geometry.objects import (
    ALL_KINDS,
    YCB_KINDS,
    ObjectSpec,
    lowest_point_height,
    object_box,
    resting_pose_on_table,
)
from reorient.planning.pivot import max_grasp_raise
from reorient.rollout.episode import run_scene
from reorient.rollout.rows import trial_row
from reorient.sim.sampling import (
    INITIAL_POSES,
    PlacedObject,
    lying_stable_poses,
    sample_scene,
    scene_rng,
    stable_rotation,
)
from reorient.sim.scene import TABLE_Z, build_scene


def test_every_vendored_scan_is_a_kind_with_its_provenance():
    assert len(YCB_KINDS) >= 6 and set(YCB_KINDS) <= set(ALL_KINDS)
    for kind in YCB_KINDS:
        spec = ObjectSpec.scan(kind)
        info = json.loads((assets.ycb_assets()[kind].mesh.parent / "provenance.json").read_text())
        np.testing.assert_allclose(spec.extents, info["extents_m"], atol=1e-4)
        assert spec.mass == pytest.approx(info["mass_kg"])
        np.testing.assert_allclose(spec.upright_axes_O(), [[0.0, 0.0, 1.0]])
        assert spec.label() == kind and spec.is_mesh
    with pytest.raises(ValueError, match=r"valid: .*sugar_box"):
        ObjectSpec.scan("cuboid")
    with pytest.raises(ValueError, match="valid kinds"):
        ObjectSpec("cracker_box", (0.1, 0.1, 0.1))


def test_scans_stand_in_a_scene_on_their_resting_poses():
    kinds = ["sugar_box", "tomato_soup_can", "bleach_cleanser"]
    placed = sample_scene(kinds, scene_rng(3, 0))
    scene = build_scene([p.spec for p in placed], [p.X_WO for p in placed])
    data = scene.make_data()
    for k, p in enumerate(placed):
        assert abs(lowest_point_height(p.spec, p.X_WO, TABLE_Z)) < 1e-9
        X = scene.object_pose(data, k)
        np.testing.assert_allclose(X, p.X_WO, atol=1e-9)
        up = p.spec.upright_axes_W(X)[0]
        assert abs(up[2]) < np.sin(np.radians(30.0))  # lying: its up axis near horizontal
        box = object_box(p.spec, X)  # table-aligned: level edges, its bottom on the table
        assert abs(box.vertices[:, 2].min() - TABLE_Z) < 1e-6


def test_lying_poses_are_drawn_by_probability_and_stable_ones_include_upright():
    assert len(lying_stable_poses("sugar_box")) == 4  # its four sides, not its top or bottom
    spec, rng = ObjectSpec.scan("sugar_box"), np.random.default_rng(0)
    ups = np.array([(stable_rotation(spec, rng) @ [0.0, 0.0, 1.0])[2] for _ in range(1000)])
    # Its resting probabilities: upright 3.0%, upside down 2.6%, on a side the rest.
    assert 0.015 < (ups > 0.99).mean() < 0.05 and 0.012 < (ups < -0.99).mean() < 0.045
    assert (np.abs(ups) < 0.1).mean() > 0.9
    (p,) = sample_scene(["sugar_box"], scene_rng(0, 0), initial="stable")
    assert abs(lowest_point_height(p.spec, p.X_WO, TABLE_Z)) < 1e-9
    with pytest.raises(ValueError, match="valid: "):
        sample_scene(["sugar_box"], scene_rng(0, 0), initial="upside_down")
    assert INITIAL_POSES == ("lying", "stable")


def _placed(kind: str, pose: int, yaw_deg: float, xy) -> PlacedObject:
    spec = ObjectSpec.scan(kind)
    R = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    X = resting_pose_on_table(spec, R @ ycb_object(kind).graph.poses[pose].R_WO, xy, TABLE_Z)
    return PlacedObject(spec, X)


def test_a_pose_too_wide_to_grasp_is_unreachable_before_anything_moves():
    # The sugar box flat on its 94 x 176 mm face: every pivot about its ground edges closes the
    # fingers across 94 mm or more.
    graph = ycb_object("sugar_box").graph
    assert graph.plan(0) is None
    res = run_scene([_placed("sugar_box", 0, 30.0, [0.5, 0.1])], mode="slip", seed=1)
    row = trial_row(res.objects[0], 0, 1, res.wall_s)
    assert row["failure"] == "unreachable" and not row["success"]
    assert row["pivots"] == 0 and row["planned_pivots"] is None and row["attempts"] == 0
    assert row["initial_pose_index"] == 0
    assert row["initial_pose_probability"] == pytest.approx(graph.poses[0].probability, abs=1e-6)
    summary = summarize([row])
    assert summary["slip"]["sugar_box"]["trials"] == 0  # excluded, counted apart
    assert summary["slip"]["sugar_box"]["excluded"] == {"unreachable": 1}


def test_an_upside_down_box_is_stood_up_in_two_pivots():
    # Standing on its top: over one side (90 deg), then up (90 deg), each planned from where the
    # last left it.
    assert [(p.source, p.target) for p in ycb_object("sugar_box").graph.plan(5)] == [(5, 3), (3, 4)]
    res = run_scene([_placed("sugar_box", 5, 30.0, [0.5, 0.1])], mode="rigid", seed=1)
    row = trial_row(res.objects[0], 0, 1, res.wall_s)
    assert row["success"], row["detail"]
    assert row["planned_pivots"] == 2 and row["pivots"] == 2
    assert row["tilt_deg"] < 5.0 and row["cycle_s"] > 0.0


def test_an_upside_down_bottle_rolls_onto_a_side_then_stands_up():
    # Standing on its cap: rolled over its shoulder onto a side (a pivot of a longer plan, judged
    # by where it lands), then stood up.
    spec, graph = ObjectSpec.bottle(), ycb_object("bottle").graph
    (cap,) = [p.index for p in graph.poses if p.normal_O[2] > 0.99]
    R = Rotation.from_euler("z", 100.0, degrees=True).as_matrix()
    X = resting_pose_on_table(spec, R @ graph.poses[cap].R_WO, [0.45, -0.15], TABLE_Z)
    box = object_box(spec, X)  # table-aligned, so that its ground edges are level
    low = np.abs(box.edges[:, :, 2] - box.vertices[:, 2].min()) < 1e-9
    assert np.all(low, axis=1).sum() == 4
    assert max_grasp_raise(spec, box) > ROUND_GRASP_RAISE  # the palm clears its base
    res = run_scene([PlacedObject(spec, X)], mode="slip", seed=1)
    row = trial_row(res.objects[0], 0, 1, res.wall_s)
    assert row["success"], row["detail"]
    assert row["planned_pivots"] == 2 and row["pivots"] == 2
    assert row["initial_pose_index"] == cap and row["tilt_deg"] < 5.0
    # The roll's contact travels over the shoulder, carrying the material point on the screw's
    # axis away and back by about 28 mm: the edge-slide check's 20 mm, noted but not a failure.
    assert row["detail"].startswith("pivot 1 of its plan would have been edge_slide")


def test_a_primitive_on_a_resting_pose_too_wide_to_grasp_is_unreachable():
    # A cuboid flat on its 75 x 160 mm face: every pivot closes the fingers across 75 mm or
    # more. However it was placed (a scene file, a lying draw, --initial stable: one code path),
    # its pivot graph has no graspable plan from there, and it is not tried.
    box = ObjectSpec.cuboid(0.045, 0.075, 0.16)
    R = Rotation.from_euler("y", 90, degrees=True).as_matrix()  # body x vertical: on 75 x 160
    X = resting_pose_on_table(box, R, [0.5, 0.1], TABLE_Z)
    res = run_scene([PlacedObject(box, X)], mode="slip", seed=1)
    row = trial_row(res.objects[0], 0, 1, res.wall_s)
    assert row["failure"] == "unreachable" and row["attempts"] == 0
    assert row["planned_pivots"] is None and row["initial_pose_index"] is not None


def test_a_scan_pivots_over_a_face_that_is_not_square_to_its_box():
    # The bleach cleanser on a face that meets its cap axis at 96 deg: a corner of its planning box,
    # outside the bottle, dips 11 mm into the table on the way; the bottle itself does not.
    spec = ObjectSpec.scan("bleach_cleanser")
    pose = ycb_object("bleach_cleanser").graph.poses[3]
    X = resting_pose_on_table(spec, pose.R_WO, [0.5, 0.1], TABLE_Z)
    box, ups = object_box(spec, X), spec.upright_axes_W(X)
    with pytest.raises(ValueError, match="into the table"):
        choose_pivot_edge(box, ups, TABLE_Z)
    screw = choose_pivot_edge(box, ups, TABLE_Z, dip_points=True)
    assert np.degrees(screw.theta) == pytest.approx(96.2, abs=0.5)
    assert np.degrees(screw.residual_tilt) < 1.0
