"""The rigid-vs-slip comparison on hand-made rows; the hand's clearance along a planned pivot."""

import mujoco
import numpy as np
import pytest

from reorient.evaluation.compare import (
    compare_modes,
    is_plannable,
    paired_rows,
    scene_objects,
)
from reorient.evaluation.report import format_comparison
from reorient.geometry.objects import ObjectSpec
from reorient.planning.ik import PandaIK
from reorient.planning.pivot import plan_pivot
from reorient.sim.clearance import (
    body_collision_geoms,
    geom_lowest_z,
    robot_lowest_points,
)
from reorient.sim.panda import HOME_Q, panda_spec
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import TABLE_Z


def row(mode, scene, index, kind, success, failure="", **extras):
    r = {"mode": mode, "scene": scene, "seed": 0, "object_index": index, "object": kind,
         "success": success, "failure": "" if success else failure}  # fmt: skip
    if failure not in ("no_edge", "grasp", "ik", "plan"):  # executed: path statistics exist
        r.update(hand_clearance_m=0.02, wrist_rotation_deg=10.0, manipulability_min=0.05)
    r.update(extras)
    return r


@pytest.fixture
def rows():
    return [
        # scene 0: rigid solves the cuboid, fails the cylinder in IK; slip solves both.
        row("rigid", 0, 0, "cuboid", True, hand_clearance_m=0.01, wrist_rotation_deg=90.0),
        row("rigid", 0, 1, "cylinder", False, "ik"),
        row("slip", 0, 0, "cuboid", True, hand_clearance_m=0.03, wrist_rotation_deg=1.0),
        row("slip", 0, 1, "cylinder", True),
        # scene 1: rigid has no path to the cuboid, slip tips it; rigid solves the cylinder,
        # slip's edge slides.
        row("rigid", 1, 0, "cuboid", False, "plan"),
        row("rigid", 1, 1, "cylinder", True),
        row("slip", 1, 0, "cuboid", False, "tipped", hand_clearance_m=0.05),
        row("slip", 1, 1, "cylinder", False, "edge_slide"),
        # scene 2 only in rigid (a killed run): left out of the comparison.
        row("rigid", 2, 0, "cuboid", True),
    ]


def test_pairs_join_pose_for_pose(rows):
    pairs = paired_rows(rows)
    assert [(a["scene"], a["object_index"]) for a, _ in pairs] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert all(a["mode"] == "rigid" and b["mode"] == "slip" for a, b in pairs)
    assert all(a["object"] == b["object"] for a, b in pairs)
    flipped = paired_rows(rows, ("slip", "rigid"))
    assert all(a["mode"] == "slip" for a, _ in flipped)


def test_plannable_fraction_success_and_only_one_mode(rows):
    cmp = compare_modes(rows)
    assert cmp.pairs == 4 and cmp.unpaired == 1
    rc, sc = cmp.get("cuboid", "rigid"), cmp.get("cuboid", "slip")
    assert (rc.trials, rc.successes, rc.plannable, rc.plannable_fraction) == (2, 1, 1, 0.5)
    assert (sc.successes, sc.plannable_fraction) == (1, 1.0)  # tipped: planned, then failed
    ry, sy = cmp.get("cylinder", "rigid"), cmp.get("cylinder", "slip")
    assert ry.plannable_fraction == 0.5 and sy.plannable_fraction == 1.0
    assert rc.failures == {"plan": 1} and sy.failures == {"edge_slide": 1}
    lo, hi = rc.ci95
    assert lo < rc.success_rate < hi
    # Path statistics only over executed pivots.
    assert rc.executed == 1 and rc.clearance_median_m == pytest.approx(0.01)
    assert sc.clearance_median_m == pytest.approx(0.04)
    assert sc.clearance_min_m == pytest.approx(0.03)
    assert rc.wrist_rotation_median_deg == pytest.approx(90.0)
    assert cmp.only["slip"] == ((0, 0, 1, "cylinder"),)
    assert cmp.only["rigid"] == ((0, 1, 1, "cylinder"),)
    text = format_comparison(cmp)
    assert "only slip solves 1: 0/1 cylinder" in text
    assert "only rigid solves 1: 1/1 cylinder" in text
    assert "1 unpaired rows left out" in text


def test_error_rows_count_as_planned_only_when_executed():
    assert not is_plannable({"failure": "error"})
    assert is_plannable({"failure": "error", "manipulability_min": 0.1})
    assert is_plannable({"failure": "disturbed"}) and not is_plannable({"failure": "ik"})


def test_rows_of_one_mode_are_refused(rows):
    rigid_only = [r for r in rows if r["mode"] == "rigid"]
    with pytest.raises(ValueError, match=r"not \['slip'\].*evaluate --mode both"):
        compare_modes(rigid_only)
    with pytest.raises(ValueError, match="two different modes"):
        paired_rows(rows, ("rigid", "rigid"))
    disjoint = [r for r in rows if r["mode"] == "rigid" or r["scene"] == 5]
    disjoint.append(row("slip", 7, 0, "cuboid", True))
    with pytest.raises(ValueError, match="no pose has rows in both modes"):
        compare_modes(disjoint)


def test_mismatched_objects_and_duplicates_are_refused(rows):
    bad = [dict(r) for r in rows]
    bad[2]["object"] = "bottle"
    with pytest.raises(ValueError, match="same --objects and --seed"):
        paired_rows(bad)
    with pytest.raises(ValueError, match="appears twice"):
        paired_rows([*rows, rows[0]])


def test_scene_objects_are_drawn_again_from_the_seed(rows):
    from reorient.sim.sampling import sample_scene, scene_rng

    placed = scene_objects(rows)
    again = sample_scene(["cuboid", "cylinder"], scene_rng(0, 1))
    np.testing.assert_allclose(placed[(0, 1, 1)].X_WO, again[1].X_WO)
    assert placed[(0, 2, 0)].spec.kind == "cuboid"
    bad = [dict(r, label="cuboid 1x1x1") if r["scene"] == 0 else r for r in rows]
    with pytest.raises(ValueError, match="seed gives"):
        scene_objects(bad)
    with pytest.raises(ValueError, match=r"not 0\.\.k-1"):
        scene_objects([r for r in rows if r["object_index"] == 1])


@pytest.fixture(scope="module")
def models():
    return panda_spec().compile(), panda_spec(slip=True).compile()


def test_geom_lowest_z_of_a_box_and_a_mesh(models):
    m, _ = models
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for g in body_collision_geoms(m, ["hand", "left_finger"])["left_finger"]:
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            R = d.geom_xmat[g].reshape(3, 3)
            corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * m.geom_size[g]
            expected = (corners @ R.T + d.geom_xpos[g])[:, 2].min()
            assert geom_lowest_z(m, d, g) == pytest.approx(expected, abs=1e-12)


def test_slip_pads_count_with_their_fingers(models):
    rigid, slip = models
    for m in models:
        geoms = body_collision_geoms(m, ["left_finger", "right_finger", "hand"])
        assert len(geoms["left_finger"]) == 6 and len(geoms["right_finger"]) == 6  # mesh + 5 pads
        assert len(geoms["hand"]) == 1
    # At the home configuration both variants give the same lowest points.
    q = np.array([HOME_Q])
    a = robot_lowest_points(rigid, q, ("hand", "left_finger"))
    b = robot_lowest_points(slip, q, ("hand", "left_finger"))
    for k in a:
        np.testing.assert_allclose(a[k], b[k], atol=1e-12)


@pytest.fixture(scope="module")
def plans():
    ik = PandaIK()
    obj = ObjectSpec.cuboid(0.05, 0.06, 0.16)
    X_WO = lying_pose(obj, 30, [0.5, 0.1])
    return {m: plan_pivot(obj, X_WO, 0, ik, HOME_Q, TABLE_Z, mode=m) for m in ("rigid", "slip")}


@pytest.mark.parametrize("mode", ["rigid", "slip"])
def test_hand_clearance_is_positive_and_below_the_tcp(plans, mode):
    plan = plans[mode]
    c = plan.hand_clearance(TABLE_Z)
    tcp = plan.X_WG_path[:, 2, 3] - TABLE_Z
    # The fingertips reach past the tcp, so the hand's lowest point lies below it, but above the
    # table (the planner refuses a pivot that touches the table).
    assert 0.0 < c < tcp.min()
    idx, z = plan.hand_lowest_z()
    assert len(idx) == len(plan.X_WG_path) and np.all(z < plan.X_WG_path[:, 2, 3])
    assert min(z) - TABLE_Z == pytest.approx(c, abs=0.005)  # every third waypoint is close
    with pytest.raises(ValueError, match="every"):
        plan.hand_lowest_z(every=0)
