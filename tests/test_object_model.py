"""The object model: one registry entry per kind, one model per object, built the same way for
all; its symmetry, roundness and grasp-raise rule, and the errors that use its symmetry."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.mesh_object import (
    GRASP_PAD_DEPTH,
    ROUND_GRASP_RAISE,
    object_model,
    symmetric_angle_deg,
)
from reorient.geometry.objects import (
    ALL_KINDS,
    KINDS,
    MESH_KINDS,
    PERCEIVED_KINDS,
    ObjectKind,
    ObjectSpec,
    object_box,
    object_kind,
    resting_pose_on_table,
)
from reorient.rollout.judge import rotation_error_rad, yaw_error_deg
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z


def _pose(R: np.ndarray) -> np.ndarray:
    X = np.eye(4)
    X[:3, :3] = R
    return X


def test_the_registry_holds_every_kind_with_its_shape_and_estimator():
    assert tuple(KINDS) == ALL_KINDS
    assert {KINDS[k].shape for k in MESH_KINDS} == {"mesh"}
    assert all(KINDS[k].mesh is not None and KINDS[k].collision_parts for k in MESH_KINDS)
    # Perceived: the kinds with an estimator (every scan is registered against its mesh).
    assert tuple(k for k in ALL_KINDS if KINDS[k].estimator is not None) == PERCEIVED_KINDS
    assert {KINDS[k].estimator for k in MESH_KINDS} == {"mesh_registration"}
    with pytest.raises(ValueError, match="valid kinds"):
        object_kind("sphere")
    with pytest.raises(ValueError, match="Unknown shape 'cone'"):
        ObjectKind("cone", "cone")
    with pytest.raises(ValueError, match="Unknown estimator"):
        ObjectKind("box2", "box", ("x", "y", "z"), estimator="lidar")


def test_every_kind_has_one_model_built_the_same_way():
    for spec in [ObjectSpec.cuboid(0.05, 0.06, 0.15), ObjectSpec.cylinder(0.03, 0.12)] + [
        ObjectSpec.scan(k) for k in MESH_KINDS
    ]:
        model = object_model(spec)
        assert model.kind == spec.kind and model.mass == pytest.approx(spec.mass)
        np.testing.assert_allclose(model.mesh.extents, spec.extents, atol=1e-6)
        assert model.graph.poses and 0.7 < model.section_fill <= 1.0 + 1e-9


@pytest.mark.parametrize(
    ("spec", "order", "round_"),
    [
        (ObjectSpec.cuboid(0.05, 0.06, 0.15), 2, False),
        (ObjectSpec.cuboid(0.05, 0.05, 0.15), 4, False),  # a square section
        (ObjectSpec.cylinder(0.03, 0.12), 0, True),  # any turn
        (ObjectSpec.bottle(), 2, True),  # nearly the same after a half turn about its axis
        (ObjectSpec.scan("tomato_soup_can"), 4, True),
        (ObjectSpec.scan("sugar_box"), 1, False),  # the scan is not symmetric within 3 mm
    ],
)
def test_symmetry_and_roundness_come_from_the_shape(spec, order, round_):
    model = object_model(spec)
    assert model.yaw_symmetry == order
    assert model.is_round == round_


def test_errors_remove_the_objects_symmetry():
    bottle = ObjectSpec.bottle()
    R = Rotation.from_euler("xz", [90, 20], degrees=True).as_matrix()
    half_turn = Rotation.from_rotvec([0, 0, np.pi]).as_matrix()  # about its own axis (body z)
    # The bottle turned by a half turn about its own axis is the same bottle.
    assert symmetric_angle_deg(bottle, R @ half_turn, R) == pytest.approx(0.0, abs=1e-4)
    assert rotation_error_rad(_pose(R @ half_turn), _pose(R), bottle) == pytest.approx(0, abs=1e-6)
    # A sugar box's half turn is not a symmetry of its scan: the error is the turn.
    box = ObjectSpec.scan("sugar_box")
    assert symmetric_angle_deg(box, R @ half_turn, R) == pytest.approx(180.0, abs=1e-6)
    # A turn about world z by 30 deg of an upright cuboid: a yaw error of 30 deg, whichever
    # symmetric copy; turned 180 deg about its long axis: none.
    cuboid = ObjectSpec.cuboid(0.05, 0.06, 0.15)
    twist = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    assert yaw_error_deg(_pose(twist), np.eye(4), cuboid) == pytest.approx(30.0)
    assert yaw_error_deg(_pose(twist @ half_turn), np.eye(4), cuboid) == pytest.approx(30.0)
    assert yaw_error_deg(_pose(twist @ half_turn), np.eye(4)) == pytest.approx(150.0)
    # A cylinder: any spin about its axis and the end-for-end flip.
    cyl = ObjectSpec.cylinder(0.03, 0.12)
    flip = Rotation.from_euler("x", 180, degrees=True).as_matrix()
    assert symmetric_angle_deg(cyl, twist @ flip, np.eye(3)) == pytest.approx(0.0, abs=1e-4)


def test_the_grasp_raise_limit_is_one_rule_for_every_kind():
    lying = Rotation.from_euler("x", 90, degrees=True).as_matrix()  # body z horizontal

    def limit(spec, R):
        X = resting_pose_on_table(spec, R, [0.5, 0.0], TABLE_Z)
        box = object_box(spec, X)
        flat = max(0.0, 0.5 * float(np.ptp(box.vertices[:, 2])) - GRASP_PAD_DEPTH)
        return object_model(spec).grasp_raise_limit(box), flat

    # Round sections lying across the grasp: the round limit.
    for spec in (ObjectSpec.cylinder(0.03, 0.12), ObjectSpec.bottle(),
                 ObjectSpec.scan("tomato_soup_can")):  # fmt: skip
        assert limit(spec, lying)[0] == ROUND_GRASP_RAISE, spec.kind
    # Flat sides, and round ones standing or upside down (closed across straight sides).
    upside_down = Rotation.from_euler("x", 180, degrees=True).as_matrix()
    for spec, R in [(ObjectSpec.cuboid(0.05, 0.06, 0.15), lying),
                    (ObjectSpec.scan("sugar_box"), lying),
                    (ObjectSpec.bottle(), upside_down),
                    (ObjectSpec.scan("tomato_soup_can"), upside_down)]:  # fmt: skip
        got, flat = limit(spec, R)
        assert got == pytest.approx(flat) and got > ROUND_GRASP_RAISE, spec.kind


def test_a_lying_scene_plans_one_pivot_per_object_through_the_graph():
    # One code path: the lying draws of the study's kinds are each one pivot from upright in
    # their pivot graph (the single pivot the lying studies take).
    for i in range(3):
        for p in sample_scene(["cuboid", "cylinder", "bottle"], scene_rng(0, i)):
            model = object_model(p.spec)
            plan = model.graph.plan(model.resting_pose(p.X_WO[:3, :3]).index)
            assert plan is not None and len(plan) == 1, (i, p.spec.label())
