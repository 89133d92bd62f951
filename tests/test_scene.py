"""Model tests in the Menagerie style: every scene kind compiles, steps 1 s, raises no warning."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.rollout.controller import settle
from reorient.sim.panda import FINGER_JOINTS, PAD_FRICTION
from reorient.sim.scene import OBJECT_FRICTION, TABLE_FRICTION, TABLE_Z, build_scene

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


def _pad_geoms(model: mujoco.MjModel) -> set[int]:
    """The finger pads: box geoms of bodies named like a finger (the slip variant's pad bodies
    too)."""
    return {
        g for g in range(model.ngeom)
        if "finger" in model.body(model.geom_bodyid[g]).name
        and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    }  # fmt: skip


@pytest.mark.parametrize("slip", [False, True])
def test_contacts_have_the_documented_friction(slip):
    """Friction of real contacts, read back from ``MjData.contact``: under an object the table's
    (its priority wins, torsional friction included), between pads and an object the pads'
    (the larger), between two objects the objects'."""
    bottom = ObjectSpec.cuboid(0.10, 0.10, 0.04)
    top = ObjectSpec.cuboid(0.05, 0.05, 0.04)
    held = ObjectSpec.cuboid(0.04, 0.03, 0.03)  # 40 mm along world x, the closing axis at home
    on_table = resting_pose_on_table(bottom, np.eye(3), [0.5, -0.3], TABLE_Z)
    on_table[2, 3] -= 0.001  # 1 mm into the table: a contact for sure
    stacked = resting_pose_on_table(top, np.eye(3), [0.5, -0.3], TABLE_Z + 0.04 - 0.001)
    scene = build_scene([bottom, top, held], [on_table, stacked, np.eye(4)], slip=slip)
    m, data = scene.model, scene.make_data()
    # Fingers 18 mm from the centre each: the 40 mm box between them is squeezed 2 mm a side.
    for name in FINGER_JOINTS:
        data.qpos[m.joint(name).qposadr[0]] = 0.018
    mujoco.mj_kinematics(m, data)
    pads = _pad_geoms(m)
    assert len(pads) == 10
    X_held = np.eye(4)
    X_held[:3, 3] = np.mean(data.geom_xpos[sorted(pads)], axis=0)
    X_WG = scene.tcp_pose(data)
    assert abs(X_WG[:3, 1] @ [1.0, 0.0, 0.0]) > 0.999  # the closing axis is world x
    scene.set_object_pose(data, 2, X_held)
    mujoco.mj_forward(m, data)

    table = m.geom("table").id
    obj = {int(m.geom(f"object_{i}_geom").id): i for i in range(3)}
    seen: dict[str, list[np.ndarray]] = {"table": [], "pad": [], "object": []}
    for c in data.contact[: data.ncon]:
        g = {int(c.geom1), int(c.geom2)}
        if table in g and g - {table} <= obj.keys():
            seen["table"].append(c.friction.copy())
        elif g & pads and g - pads <= obj.keys():
            assert obj[next(iter(g - pads))] == 2
            seen["pad"].append(c.friction.copy())
        elif g <= obj.keys() and len(g) == 2:
            assert g == {obj_id for obj_id, i in obj.items() if i < 2}
            seen["object"].append(c.friction.copy())
    expected = {"table": TABLE_FRICTION, "pad": PAD_FRICTION, "object": OBJECT_FRICTION}
    for kind, frictions in seen.items():
        assert frictions, f"no {kind} contact"
        slide, spin, _ = expected[kind]  # geom friction: (slide, spin, roll)
        for f in frictions:
            # Elliptic cones with condim 4: (slide, slide, spin, roll, roll).
            assert f[0] == pytest.approx(slide) and f[1] == pytest.approx(slide), kind
            assert f[2] == pytest.approx(spin), kind
    # The pads squeeze the held object from both sides.
    pad_bodies = {
        m.body(m.geom_bodyid[g]).name
        for c in data.contact[: data.ncon]
        for g in (int(c.geom1), int(c.geom2))
        if g in pads
    }
    assert len(pad_bodies) == 2, pad_bodies
