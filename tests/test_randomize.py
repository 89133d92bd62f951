"""Randomisation specs (parsing, refusals with their place), per-scene draws, and each physics
factor read back from the compiled model or its data."""

import json

import mujoco
import numpy as np
import pytest

from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.planning.pivot import PlanningFailure
from reorient.rollout import attempt, episode
from reorient.sim.panda import ARM_ACTUATORS, FINGER_JOINTS, GRIPPER_ACTUATOR, SLIP_JOINTS
from reorient.sim.physics import FACTORS, Physics, PoseNoise
from reorient.sim.randomize import (
    Distribution,
    Randomization,
    RandomizationError,
    load_randomization,
    parse_randomization,
)
from reorient.sim.sampling import PlacedObject, sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z, build_scene

SPEC_TOML = """
table_friction = 0.8
pad_friction = { dist = "uniform", low = 0.7, high = 1.3 }
actuator_gain_scale = { dist = "log-uniform", low = 0.3, high = 3.0 }
timestep = { dist = "fixed", value = 0.0015 }
"""
#: Every factor away from its nominal value.
OFF_NOMINAL = Physics(
    table_friction=0.3, object_friction=0.5, pad_friction=0.7, mass_scale=2.0, size_scale=1.2,
    hinge_damping=0.01, hinge_frictionloss=0.002, actuator_gain_scale=0.5,
    gripper_force_scale=1.5, pose_noise_m=0.004, yaw_noise_deg=2.0, timestep=0.0015,
)  # fmt: skip


def test_toml_and_json_specs_parse_alike(tmp_path):
    toml = tmp_path / "spec.toml"
    toml.write_text(SPEC_TOML)
    as_json = {
        "table_friction": 0.8,
        "pad_friction": {"dist": "uniform", "low": 0.7, "high": 1.3},
        "actuator_gain_scale": {"dist": "log-uniform", "low": 0.3, "high": 3.0},
        "timestep": {"dist": "fixed", "value": 0.0015},
    }
    (tmp_path / "spec.json").write_text(json.dumps(as_json))
    a, b = load_randomization(toml), load_randomization(tmp_path / "spec.json")
    assert a == b
    assert a.randomized == ["pad_friction", "actuator_gain_scale"]
    assert a["table_friction"] == Distribution.fixed(0.8)
    assert a["mass_scale"] == Distribution.fixed(1.0)  # left out: nominal
    assert set(a.to_json()) == set(FACTORS)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("sand_friction = 0.5", "unknown factor 'sand_friction'; valid factors: table_friction"),
        ('mass_scale = "heavy"', "[mass_scale]: expected a number, got 'heavy'"),
        ('mass_scale = { dist = "normal", low = 1, high = 2 }',
         "[mass_scale] dist: 'normal' is not a distribution; valid: fixed, uniform, log-uniform"),
        ('mass_scale = { dist = "uniform", low = 1 }', "[mass_scale]: missing key(s) ['high']"),
        ('mass_scale = { dist = "fixed", value = 1, low = 0 }', "[mass_scale]: unknown key(s)"),
        ('mass_scale = { dist = "uniform", low = 2, high = 1 }', "low (2) must be below high (1)"),
        ('timestep = { dist = "uniform", low = 0.001, high = 0.004 }',
         "[timestep] high = 0.004 is outside the range (0, 0.0025]"),
        ("table_friction = 0", "[table_friction] = 0 is outside the range (0, 10]"),
        ('hinge_damping = { dist = "log-uniform", low = 0, high = 1 }',
         "log-uniform needs low > 0"),
        ("mass_scale = [1, 2", "not valid TOML"),
    ],
)  # fmt: skip
def test_a_malformed_spec_is_refused_with_its_place(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(f"# a spec\n{text}\n")
    with pytest.raises(RandomizationError) as err:
        load_randomization(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value)


def test_toml_syntax_errors_give_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('table_friction = 0.5\n\nmass_scale = { dist = "uniform", low = 1 high = 2 }\n')
    with pytest.raises(RandomizationError, match=r"line 3"):
        load_randomization(path)
    with pytest.raises(RandomizationError, match=r"\.toml or \.json"):
        load_randomization(tmp_path / "spec.yaml")


def test_draws_depend_on_seed_and_scene_alone():
    spec = parse_randomization(
        {
            "pad_friction": {"dist": "uniform", "low": 0.2, "high": 1.5},
            "mass_scale": {"dist": "log-uniform", "low": 0.3, "high": 3},
        }
    )
    a, b = spec.draw(4, 7), spec.draw(4, 7)
    assert a == b
    assert spec.draw(4, 8) != a and spec.draw(5, 7) != a
    # One factor's draws do not change when another factor's distribution does.
    other = parse_randomization({"pad_friction": {"dist": "uniform", "low": 0.2, "high": 1.5}})
    assert other.draw(4, 7).pad_friction == a.pad_friction
    assert other.draw(4, 7).mass_scale == 1.0
    draws = np.array([[spec.draw(0, i).pad_friction, spec.draw(0, i).mass_scale]
                      for i in range(400)])  # fmt: skip
    assert draws[:, 0].min() >= 0.2 and draws[:, 0].max() < 1.5
    assert draws[:, 1].min() >= 0.3 and draws[:, 1].max() < 3.0
    # log-uniform over [0.3, 3): median at the geometric mean, 0.95
    assert np.median(draws[:, 1]) == pytest.approx(np.sqrt(0.3 * 3.0), rel=0.15)
    assert Randomization().draw(0, 0) == Physics()
    with pytest.raises(RandomizationError, match="outside the range"):
        spec.with_fixed("timestep", 0.01)
    with pytest.raises(RandomizationError, match="valid factors"):
        spec.with_fixed("gravity", 1.0)


def _scene(physics, slip):
    objs = [ObjectSpec.cuboid(0.05, 0.06, 0.16), ObjectSpec.cylinder(0.03, 0.14)]
    poses = [resting_pose_on_table(o, np.eye(3), [0.5, -0.2 + 0.3 * i], TABLE_Z)
             for i, o in enumerate(objs)]  # fmt: skip
    return build_scene(objs, poses, slip=slip, physics=physics)


@pytest.mark.parametrize("slip", [False, True])
def test_each_factor_reaches_the_compiled_model(slip):
    base, off = _scene(Physics(), slip), _scene(OFF_NOMINAL, slip)
    m0, m = base.model, off.model
    assert m.opt.timestep == 0.0015 and m0.opt.timestep == 0.002
    table = m.geom("table").id
    assert m.geom_friction[table, 0] == 0.3
    np.testing.assert_array_equal(m.geom_friction[table, 1:], m0.geom_friction[table, 1:])
    for i in range(2):
        g = m.geom(f"object_{i}_geom").id
        assert m.geom_friction[g, 0] == 0.5
        b = off.body_ids[i]
        assert m.body_mass[b] == pytest.approx(2.0 * m0.body_mass[b])
        np.testing.assert_allclose(m.body_inertia[b], 2.0 * m0.body_inertia[b])
    pads = [g for g in range(m.ngeom) if "finger" in m.body(m.geom_bodyid[g]).name
            and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]  # fmt: skip
    assert len(pads) == 10 and all(m.geom_friction[g, 0] == 0.7 for g in pads)
    if slip:
        for name in SLIP_JOINTS:
            dof = m.joint(name).dofadr[0]
            assert m.dof_damping[dof] == 0.01 and m.dof_frictionloss[dof] == 0.002
    for name in ARM_ACTUATORS:
        a = m.actuator(name).id
        assert m.actuator_gainprm[a, 0] == pytest.approx(0.5 * m0.actuator_gainprm[a, 0])
        assert m.actuator_biasprm[a, 1] == pytest.approx(0.5 * m0.actuator_biasprm[a, 1])
        assert m.actuator_biasprm[a, 2] == m0.actuator_biasprm[a, 2]  # damping kept
    g = m.actuator(GRIPPER_ACTUATOR).id
    np.testing.assert_allclose(m.actuator_forcerange[g], 1.5 * m0.actuator_forcerange[g])


def test_servo_and_gripper_forces_scale():
    """The force the servos actually apply, from ``MjData.actuator_force``: an arm servo 0.01 rad
    off its target, the gripper commanded shut on open fingers (below its force limit)."""
    forces = []
    for physics in (Physics(), OFF_NOMINAL):
        scene = _scene(physics, False)
        m, d = scene.model, scene.make_data()
        d.ctrl[scene.arm_actuator_ids[3]] += 0.01
        d.ctrl[scene.gripper_actuator_id] = 0.5 * m.actuator_ctrlrange[scene.gripper_actuator_id, 1]
        mujoco.mj_forward(m, d)
        forces.append((d.actuator_force[scene.arm_actuator_ids[3]],
                       d.actuator_force[scene.gripper_actuator_id]))  # fmt: skip
    (arm0, grip0), (arm1, grip1) = forces
    assert arm0 != 0.0 and arm1 == pytest.approx(0.5 * arm0, rel=1e-6)
    assert grip0 != 0.0 and grip1 == pytest.approx(1.5 * grip0, rel=1e-6)


@pytest.mark.parametrize("slip", [False, True])
def test_real_contacts_have_the_drawn_friction(slip):
    """Friction of real contacts, from ``MjData.contact``: the table's under an object, the pads'
    on a held object even below the objects' friction (the pads' priority), the objects' between
    two objects; every other contact parameter as in the nominal scene."""
    physics = Physics(table_friction=0.3, object_friction=1.2, pad_friction=0.4)
    bottom, top = ObjectSpec.cuboid(0.10, 0.10, 0.04), ObjectSpec.cuboid(0.05, 0.05, 0.04)
    held = ObjectSpec.cuboid(0.04, 0.03, 0.03)
    on_table = resting_pose_on_table(bottom, np.eye(3), [0.5, -0.3], TABLE_Z)
    on_table[2, 3] -= 0.001
    stacked = resting_pose_on_table(top, np.eye(3), [0.5, -0.3], TABLE_Z + 0.04 - 0.001)
    seen = {}
    for p in (Physics(), physics):
        scene = build_scene([bottom, top, held], [on_table, stacked, np.eye(4)], slip=slip,
                            physics=p)  # fmt: skip
        m, d = scene.model, scene.make_data()
        for name in FINGER_JOINTS:
            d.qpos[m.joint(name).qposadr[0]] = 0.018  # the 40 mm box squeezed 2 mm a side
        mujoco.mj_kinematics(m, d)
        pads = {g for g in range(m.ngeom) if "finger" in m.body(m.geom_bodyid[g]).name
                and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX}  # fmt: skip
        X = np.eye(4)
        X[:3, 3] = np.mean(d.geom_xpos[sorted(pads)], axis=0)
        scene.set_object_pose(d, 2, X)
        mujoco.mj_forward(m, d)
        table, objs = m.geom("table").id, {m.geom(f"object_{i}_geom").id for i in range(3)}
        by_kind: dict[str, list] = {"table": [], "pad": [], "object": []}
        for c in d.contact[: d.ncon]:
            g = {int(c.geom1), int(c.geom2)}
            kind = "table" if table in g else "pad" if g & pads else "object" if g <= objs else ""
            if kind:
                by_kind[kind].append((c.friction.copy(), c.solref.copy(), c.solimp.copy(), c.dim))
        seen[p] = by_kind
    expected = {"table": 0.3, "pad": 0.4, "object": 1.2}
    for kind, contacts in seen[physics].items():
        assert contacts, f"no {kind} contact"
        assert all(f[0] == f[1] == pytest.approx(expected[kind]) for f, *_ in contacts), kind
        for (f, *rest), (f0, *rest0) in zip(contacts, seen[Physics()][kind], strict=True):
            np.testing.assert_array_equal(f[2:], f0[2:])  # torsional and rolling kept
            for a, b in zip(rest, rest0, strict=True):
                np.testing.assert_array_equal(a, b)  # solref, solimp, condim kept


def test_size_scale_scales_the_primitives_and_not_the_bottle():
    kinds = ["cuboid", "cylinder", "bottle"]
    a = sample_scene(kinds, scene_rng(3, 1))
    b = sample_scene(kinds, scene_rng(3, 1), size_scale=1.2)
    for p, q in zip(a, b, strict=True):
        ratio = 1.0 if p.spec.kind == "bottle" else 1.2
        np.testing.assert_allclose(q.spec.extents, ratio * p.spec.extents)


def test_pose_noise_has_the_drawn_spread():
    noise = PoseNoise(Physics(pose_noise_m=0.003, yaw_noise_deg=2.0), np.random.default_rng(1))
    X = np.eye(4)
    X[:3, 3] = [0.5, 0.1, 0.03]
    out = np.array([noise(X) for _ in range(3000)])
    d = out[:, :2, 3] - X[:2, 3]
    assert np.std(d, axis=0) == pytest.approx([0.003, 0.003], rel=0.08)
    assert np.all(out[:, 2, 3] == 0.03)  # height kept
    yaw = np.degrees(np.arctan2(out[:, 1, 0], out[:, 0, 0]))
    assert np.std(yaw) == pytest.approx(2.0, rel=0.08)
    np.testing.assert_allclose(out[:, 2, :3], np.tile([0.0, 0.0, 1.0], (3000, 1)), atol=1e-12)


def test_the_planner_is_given_the_noisy_pose(monkeypatch):
    """run_scene hands plan_pivot the noisy pose, and the scene's object stays where it is."""
    seen = []

    def fake_plan(obj, X_WO, *args, **kwargs):
        seen.append(X_WO)
        raise PlanningFailure("plan", "stopped by the test")

    monkeypatch.setattr(attempt, "plan_pivot", fake_plan)
    obj = ObjectSpec.cuboid(0.05, 0.06, 0.16)
    X = resting_pose_on_table(obj, np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]), [0.5, 0.0],
                              TABLE_Z)  # fmt: skip
    physics = Physics(pose_noise_m=0.01)
    noise = PoseNoise(physics, np.random.default_rng(0))
    result = episode.run_scene([PlacedObject(obj, X)], mode="slip", physics=physics,
                               pose_noise=noise)  # fmt: skip
    true_pose = result.objects[0].X_WO_initial
    offsets = [np.linalg.norm(p[:2, 3] - true_pose[:2, 3]) for p in seen]
    assert seen and all(0.0 < o < 0.06 for o in offsets)
    assert result.objects[0].failure == "plan"
