"""Explicit scene files: the format round-trips, and malformed files say where and what is wrong."""

import json

import numpy as np
import pytest

from reorient.evaluation.runner import evaluate
from reorient.geometry.objects import lowest_point_height
from reorient.sim import scene_file
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z
from reorient.sim.scene_file import (
    MAX_DROP,
    MAX_OVERLAP,
    MAX_SINK,
    MIN_GAP,
    SceneFileError,
    load_scene_file,
    parse_scenes,
    write_scene_file,
)

QUARTER_X = [0.7071068, 0.7071068, 0.0, 0.0]  # 90 degrees about x: a body-z axis lies along -y


def _cuboid(**obj):
    """The 50 x 60 x 150 mm cuboid lying on its 50 x 150 face, long axis along -y: at (x, y) its
    footprint is x +- 25 mm by y +- 75 mm."""
    base = {"kind": "cuboid", "dimensions": [0.05, 0.06, 0.15], "position": [0.5, 0.1],
            "orientation": QUARTER_X}  # fmt: skip
    base.update(obj)
    return {k: v for k, v in base.items() if v is not None}


def _doc(**obj):
    return {"scenes": [{"objects": [_cuboid(**obj)]}]}


def test_written_scenes_load_back_identically(tmp_path):
    scenes = [sample_scene(["cuboid", "cylinder", "bottle"], scene_rng(2, i)) for i in range(3)]
    write_scene_file(scenes, tmp_path / "s.json")
    loaded = load_scene_file(tmp_path / "s.json")
    assert len(loaded) == 3
    for a, b in zip(scenes, loaded, strict=True):
        for p, q in zip(a, b, strict=True):
            assert p.spec.kind == q.spec.kind
            np.testing.assert_allclose(p.spec.size, q.spec.size, atol=1e-6)
            np.testing.assert_allclose(p.X_WO, q.X_WO, atol=1e-6)


def test_an_object_with_no_model_is_flagged_and_written_back(tmp_path):
    (placed,) = parse_scenes(_doc(unknown=True))
    assert placed[0].unknown and not parse_scenes(_doc())[0][0].unknown
    write_scene_file([placed], tmp_path / "u.json")
    assert load_scene_file(tmp_path / "u.json")[0][0].unknown
    # and planned only from the cameras
    with pytest.raises(ValueError, match="need --perception depth"):
        evaluate(["slip"], None, None, 0, tmp_path / "out", scene_file=tmp_path / "u.json",
                 progress=False)  # fmt: skip
    with pytest.raises(ValueError, match="need --perception depth"):
        evaluate(["slip"], ["unknown:cuboid"], 1, 0, tmp_path / "out2", progress=False)
    with pytest.raises(ValueError, match=r"unknown:<kind>"):
        evaluate(["slip"], ["unknown:sphere"], 1, 0, tmp_path / "out3", progress=False)


def test_two_coordinate_position_rests_the_object_on_the_table():
    (placed,) = parse_scenes(_doc(kind="cylinder", dimensions=[0.025, 0.14]))
    (p,) = placed
    np.testing.assert_allclose(p.X_WO[:2, 3], [0.5, 0.1])
    assert lowest_point_height(p.spec, p.X_WO, TABLE_Z) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(p.X_WO[:3, 2], [0.0, -1.0, 0.0], atol=1e-6)  # lying along -y


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"kind": "sphere"}, r"objects\[0\]\.kind: unknown kind 'sphere'; valid kinds"),
        ({"dimensions": [0.05, 0.06]}, r"dimensions: expected \[x, y, z\] \[m\], a list of 3"),
        ({"dimensions": None}, r"a cuboid needs dimensions \[x, y, z\]"),
        ({"dimensions": [0.05, -0.06, 0.1]}, "sizes must be positive"),
        ({"kind": "bottle"}, "the bottle is a vendored YCB scan and takes no dimensions"),
        ({"position": [0.5]}, r"position: expected \[x, y\] or \[x, y, z\]"),
        ({"orientation": [0.0, 0.0, 90.0]}, r"orientation: expected \[w, x, y, z\]"),
        ({"orientation": [1.0, 0.2, 0.0, 0.0]}, "has norm 1, this one 1.0198"),
        ({"colour": "red"}, r"unknown key\(s\) \['colour'\]; valid keys"),
        ({"position": [0.5, float("nan")]}, "finite numbers"),
        ({"unknown": "yes"}, r"objects\[0\]\.unknown: true or false"),
    ],
)
def test_malformed_objects_are_rejected_with_where_and_why(change, message):
    with pytest.raises(SceneFileError, match=message):
        parse_scenes(_doc(**change), "f.json")


def test_malformed_documents_are_rejected(tmp_path):
    for doc, message in [
        ([], 'a JSON object with a "scenes" list'),
        ({"scenes": []}, "non-empty list"),
        ({"scenes": [{"objects": []}]}, r"scenes\[0\]\.objects: a scene needs at least one"),
        ({"scenes": [[{"kind": "cuboid"}]]}, r'scenes\[0\]: expected \{"objects"'),
    ]:
        with pytest.raises(SceneFileError, match=message):
            parse_scenes(doc)
    path = tmp_path / "bad.json"
    path.write_text('{"scenes": [')
    with pytest.raises(SceneFileError, match=r"bad\.json: not valid JSON"):
        load_scene_file(path)
    with pytest.raises(SceneFileError, match="cannot read the scene file"):
        load_scene_file(tmp_path / "missing.json")
    path.write_text(json.dumps(_doc(kind="sphere")))
    with pytest.raises(SceneFileError, match=r"bad.json: scenes\[0\]\.objects\[0\]\.kind"):
        load_scene_file(path)


def test_the_documented_example_loads():
    doc = scene_file.__doc__
    assert doc is not None
    example = json.loads(doc[doc.index("    {") : doc.index("Keys of an object")])
    (scene,) = parse_scenes(example, "example")
    assert [p.spec.kind for p in scene] == ["cuboid", "cylinder", "bottle"]
    for p in scene:
        assert abs(lowest_point_height(p.spec, p.X_WO, TABLE_Z)) < 1e-6


def test_a_valid_scene_at_the_limits_loads(tmp_path):
    """Objects 6 mm apart and 6 mm from the robot base, one footprint reaching to 1 mm of the
    table's edge, one given 4 mm into the table and one 0.25 m above it: all accepted."""
    objects = [
        _cuboid(position=[0.5, 0.1]),  # y 0.025..0.175
        _cuboid(position=[0.5, 0.1 + 0.15 + 0.006]),  # 6 mm beyond the first along y
        _cuboid(position=[0.08 + 0.006 + 0.025, 0.0]),  # 6 mm in front of the base
        _cuboid(position=[0.949 - 0.025, -0.5]),  # footprint x up to 0.949
        _cuboid(position=[0.5, -0.3, 0.03 - 0.004]),  # lowest point 4 mm below the table top
        _cuboid(position=[-0.5, 0.3, 0.03 + 0.25]),  # dropped from 0.25 m
    ]
    path = tmp_path / "ok.json"
    path.write_text(json.dumps({"scenes": [{"objects": objects}]}))
    (scene,) = load_scene_file(path)
    assert len(scene) == len(objects)
    heights = [lowest_point_height(p.spec, p.X_WO, TABLE_Z) for p in scene]
    assert heights[4] == pytest.approx(-0.004, abs=1e-9)
    assert heights[5] == pytest.approx(0.25, abs=1e-9)


def test_placement_rules_are_five_mm_one_mm_and_three_tenths_of_a_metre():
    assert MIN_GAP == 0.005 and MAX_SINK == 0.005 and MAX_DROP == 0.3 and MAX_OVERLAP == 0.001


@pytest.mark.parametrize(
    ("change", "message"),
    [
        # Centre on the table, footprint past its +x edge (0.95 m): x 0.905..0.955.
        (
            {"position": [0.93, 0.0]},
            r"objects\[0\]: not on the table: its footprint spans "
            r"x 0\.905\.\.0\.955, y -0\.075\.\.0\.075 m, the table top x -0\.95\.\.0\.95",
        ),
        # Long axis along -y, centre 0.9 m out: y 0.825..0.975.
        ({"position": [0.3, 0.9]}, r"objects\[0\]: not on the table: .*y 0\.825\.\.0\.975"),
        ({"position": [1.5, 0.0]}, r"objects\[0\]: not on the table"),
        # 60 mm lying height, centre at 20 mm: the lowest point 10 mm into the table.
        (
            {"position": [0.5, 0.1, 0.02]},
            r"objects\[0\]\.position: its lowest point is 10\.0 mm "
            r"below the table top \(z = 0 m\); at most 5 mm is allowed",
        ),
        (
            {"position": [0.5, 0.1, 0.03 + 0.31]},
            r"objects\[0\]\.position: its lowest point is "
            r"0\.310 m above the table top \(z = 0 m\); at most 0\.3 m is allowed",
        ),
        # On the base (x -0.16..0.08, y -0.10..0.10), and 3 mm in front of it.
        (
            {"position": [0.0, 0.0]},
            r"objects\[0\]: on the robot base: its footprint is within "
            r"5 mm of the base's \(x -0\.16\.\.0\.08, y -0\.10\.\.0\.10 m; gap 0\.0 mm\)",
        ),
        (
            {"position": [0.08 + 0.003 + 0.025, 0.0]},
            r"objects\[0\]: on the robot base: .*gap 3\.0 mm",
        ),
        # Behind the base, overhanging its back edge (x -0.16): x -0.175..-0.125.
        ({"position": [-0.15, 0.0]}, r"objects\[0\]: on the robot base: .*gap 0\.0 mm"),
    ],
)
def test_objects_off_the_table_or_on_the_base_are_rejected(change, message):
    with pytest.raises(SceneFileError, match=r"^f\.json: scenes\[0\]\." + message):
        parse_scenes(_doc(**change), "f.json")


def test_objects_may_touch_but_not_overlap_and_an_overlap_names_both(tmp_path):
    # The cuboid's footprint spans y 0.025..0.175 at x 0.5: a second one starting at y 0.175 + d
    # is d apart (d < 0: overlapping by -d).
    def beside(d):
        return _cuboid(position=[0.5, 0.1 + 0.15 + d])

    for d in (0.006, 0.0, -0.0005, -0.0009):  # apart, touching, lying against it
        assert len(parse_scenes({"scenes": [{"objects": [_cuboid(), beside(d)]}]})[0]) == 2
    doc = {"scenes": [{"objects": [_cuboid()]}, {"objects": [_cuboid(), beside(-0.0015)]}]}
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(
        SceneFileError,
        match=r"^.*scene\.json: scenes\[1\]\.objects\[1\]: overlaps objects\[0\] by 1\.5 mm "
        r"\(footprints\); objects may touch, overlapping by at most 1 mm$",
    ):
        load_scene_file(path)
    # Overlapping, the later of the two named first: object 2 lies across object 0.
    across = _cuboid(position=[0.52, 0.1], orientation=[1.0, 0.0, 0.0, 0.0])
    far = _cuboid(position=[0.5, -0.3])
    with pytest.raises(
        SceneFileError, match=r"^f\.json: scenes\[0\]\.objects\[2\]: overlaps objects\[0\] by "
    ):
        parse_scenes({"scenes": [{"objects": [_cuboid(), far, across]}]}, "f.json")
