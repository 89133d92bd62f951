"""Explicit scene files: the format round-trips, and malformed files say where and what is wrong."""

import json

import numpy as np
import pytest

from reorient.geometry.objects import lowest_point_height
from reorient.sim.sampling import sample_scene, scene_rng
from reorient.sim.scene import TABLE_Z
from reorient.sim.scene_file import (
    SceneFileError,
    load_scene_file,
    parse_scenes,
    write_scene_file,
)

QUARTER_X = [0.7071068, 0.7071068, 0.0, 0.0]  # 90 degrees about x: a body-z axis lies along -y


def _doc(**obj):
    base = {"kind": "cuboid", "dimensions": [0.05, 0.06, 0.15], "position": [0.5, 0.1],
            "orientation": QUARTER_X}  # fmt: skip
    base.update(obj)
    return {"scenes": [{"objects": [{k: v for k, v in base.items() if v is not None}]}]}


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
        ({"kind": "bottle"}, "the bottle is the vendored YCB scan and takes no dimensions"),
        ({"position": [0.5]}, r"position: expected \[x, y\] or \[x, y, z\]"),
        ({"orientation": [0.0, 0.0, 90.0]}, r"orientation: expected \[w, x, y, z\]"),
        ({"orientation": [1.0, 0.2, 0.0, 0.0]}, "has norm 1, this one 1.0198"),
        ({"colour": "red"}, r"unknown key\(s\) \['colour'\]; valid keys"),
        ({"position": [0.5, float("nan")]}, "finite numbers"),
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
