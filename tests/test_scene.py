"""Model tests in the Menagerie style: every scene kind compiles, steps 1 s, raises no warning."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.rollout.controller import settle
from reorient.sim.scene import TABLE_Z, build_scene

LYING = Rotation.from_euler("x", 90, degrees=True).as_matrix()

KINDS = {
    "cuboid": ObjectSpec.cuboid(0.05, 0.06, 0.16),
    "cylinder": ObjectSpec.cylinder(0.03, 0.14),
    "bottle": ObjectSpec.bottle(),
}


def _lying_scene(objs):
    xy = [[0.5, -0.25 + 0.25 * i] for i in range(len(objs))]
    poses = [resting_pose_on_table(o, LYING, p, TABLE_Z) for o, p in zip(objs, xy, strict=True)]
    return build_scene(objs, poses)


@pytest.mark.parametrize("kind", [*KINDS, "all"])
def test_scene_compiles_steps_and_raises_no_warning(kind):
    objs = list(KINDS.values()) if kind == "all" else [KINDS[kind]]
    scene = _lying_scene(objs)
    data = scene.make_data()
    for _ in range(int(1.0 / scene.model.opt.timestep)):
        mujoco.mj_step(scene.model, data)
    assert all(w.number == 0 for w in data.warning), [w.number for w in data.warning]
    assert np.all(np.isfinite(data.qpos))


def test_objects_settle_on_the_table():
    scene = _lying_scene(list(KINDS.values()))
    data = scene.make_data()
    settle(scene, data)
    for i in range(len(scene.objects)):
        v, w = scene.object_velocity(data, i)
        assert np.linalg.norm(v) < 0.01 and np.linalg.norm(w) < 0.1
        z = scene.object_pose(data, i)[2, 3]
        assert TABLE_Z < z < TABLE_Z + 0.06  # lying, not standing and not sunk into the table


def test_tcp_site_sits_between_the_fingertips():
    scene = _lying_scene([KINDS["cuboid"]])
    data = scene.make_data()
    left = data.xpos[scene.model.body("left_finger").id]
    right = data.xpos[scene.model.body("right_finger").id]
    X_WG = scene.tcp_pose(data)
    # The fingers' frames sit 0.0584 m below the hand; the tcp is 0.045 m further along hand z.
    mid = 0.5 * (left + right)
    np.testing.assert_allclose(mid + 0.045 * X_WG[:3, 2], X_WG[:3, 3], atol=1e-3)
    # Closing axis (tcp +y) joins the two fingers.
    d = (left - right) / np.linalg.norm(left - right)
    assert abs(abs(d @ X_WG[:3, 1]) - 1.0) < 1e-6


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="valid kinds"):
        ObjectSpec("sphere", (0.1,))
    with pytest.raises(ValueError, match="positive size"):
        ObjectSpec.cuboid(0.05, -0.1, 0.1)
    with pytest.raises(ValueError, match="poses"):
        build_scene([KINDS["cuboid"]], [])
