"""An object's motion exported for a real arm (1 kHz joint commands, gripper, limits), and its
open-loop replay in simulation judged as a rollout is."""

import json

import numpy as np
import pytest

from reorient.cli import main
from reorient.geometry.edges import GRASP_MARGIN
from reorient.geometry.objects import ObjectSpec
from reorient.planning.ik import PandaIK
from reorient.planning.limits import COMMAND_DT
from reorient.rollout.episode import run_scene
from reorient.rollout.export import FORMAT, export_plan, load_plan, replay_plan, write_plan
from reorient.sim.sampling import PlacedObject, lying_pose
from reorient.sim.scene_file import write_scene_file

CUBOID = ObjectSpec.cuboid(0.05, 0.06, 0.16)


@pytest.fixture(scope="module")
def scene():
    return [PlacedObject(CUBOID, lying_pose(CUBOID, 30.0, [0.5, 0.1]))]


def test_an_exported_plan_replays_open_loop_to_the_rollouts_result(scene, tmp_path):
    ik = PandaIK()
    rollout = run_scene(scene, mode="slip", ik=ik).objects[0]
    plan = export_plan(scene, 0, "slip", ik=ik)
    assert plan["format"] == FORMAT and plan["command_dt_s"] == COMMAND_DT
    names = [s["name"] for s in plan["segments"]]
    assert names == ["open", "approach", "descent", "close", "pivot", "release", "retreat"]
    for seg in plan["segments"]:
        if seg["type"] == "joint":
            q = np.asarray(seg["q"])
            assert q.shape[1] == 7
            assert seg["duration_s"] == pytest.approx((len(q) - 1) * COMMAND_DT)
            assert np.abs(np.diff(q, axis=0)).max() < 2.61 * COMMAND_DT  # within the speed limit
    assert all(v["ok"] for v in plan["limits"]["segments"].values())
    opened, close, release = (plan["segments"][k] for k in (0, 3, 5))
    assert close["action"] == "grasp" and close["width_m"] == pytest.approx(0.05, abs=1e-3)
    # The fingers open only as wide as the grasp needs (plus its margin), as in a rollout.
    assert opened["action"] == release["action"] == "open"
    assert opened["width_m"] == release["width_m"] == pytest.approx(0.05 + GRASP_MARGIN, abs=1e-3)
    path = tmp_path / "plan.json"
    write_plan(plan, path)
    replayed = replay_plan(load_plan(path))
    assert rollout.metrics.success and replayed.success
    goal = np.asarray(plan["expected"]["X_WO_goal"])
    assert np.linalg.norm(goal[:3, 3] - rollout.X_WO_goal[:3, 3]) < 0.005  # the same plan


def test_export_and_replay_on_the_command_line(scene, tmp_path, capsys):
    file = tmp_path / "scene.json"
    write_scene_file([scene], file)
    out = tmp_path / "p.json"
    assert main(["export", "--scene", str(file), "--object", "0", "--out", str(out)]) == 0
    assert "approach ok" in capsys.readouterr().out
    assert main(["replay", str(out)]) == 0
    assert "object 0 ok" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "other"}))
    with pytest.raises(SystemExit) as err:
        main(["replay", str(bad)])
    assert err.value.code == 2 and "not a reorient-plan/1 plan" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["export", "--scene", str(file), "--object", "3", "--out", str(out)])
    assert "object index 3 is out of range" in capsys.readouterr().err
