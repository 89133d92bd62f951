"""Rollout recording: a small scene written to an ``.rrd`` file, checked with the rerun CLI."""

import mujoco
import numpy as np
import pytest
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from reorient.geometry.obb import OrientedBox
from reorient.geometry.objects import ObjectSpec, resting_pose_on_table
from reorient.rollout.episode import run_scene
from reorient.rollout.recording import RolloutRecorder, _xyzw_from_wxyz, verify_recording
from reorient.sim.sampling import PlacedObject, lying_pose
from reorient.sim.scene import TABLE_Z, build_scene

SIZE = (0.05, 0.06, 0.16)


def test_quaternion_order_is_converted_once():
    np.testing.assert_array_equal(_xyzw_from_wxyz([1.0, 2.0, 3.0, 4.0]), [2.0, 3.0, 4.0, 1.0])
    np.testing.assert_array_equal(_xyzw_from_wxyz([[1, 0, 0, 0]] * 2), [[0, 0, 0, 1]] * 2)


def test_rollout_recording_is_valid_and_has_bodies(tmp_path, entities):
    obj = ObjectSpec.cuboid(*SIZE)
    lying = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    scene = build_scene([obj], [resting_pose_on_table(obj, lying, [0.5, 0.0], TABLE_Z)])
    data = scene.make_data()
    path = tmp_path / "sub" / "rollout.rrd"
    logged = 0
    with RolloutRecorder(scene, path, recording_name="test", every=5) as rec:
        rec.log_static_scene()
        rec.log_static_scene()  # second call is a no-op
        X_WO = scene.object_pose(data, 0)
        box = OrientedBox.from_box(SIZE, X_WO)
        rec.log_obb("obb", box, static=True)
        rec.log_edges("edges/ground", box.edges[:2], color=(255, 0, 0), radius=0.003)
        rec.log_screw_axis("screw", box.edges[0, 0], box.edges[0, 1] - box.edges[0, 0], 0.1)
        tcp = []
        for _ in range(50):
            mujoco.mj_step(scene.model, data)
            tcp.append(scene.tcp_pose(data)[:3, 3])
            if rec.log_state(data):
                logged += 1
                rec.log_scalars({"gripper_opening": float(data.qpos[7] + data.qpos[8]), "t": 0.0})
        rec.log_path("tcp/actual", np.array(tcp))
        rec.log_path("tcp/planned", np.array(tcp) + 0.01, color=(0, 255, 0), static=False)
        rec.log_frames("frames", np.stack([X_WO, scene.tcp_pose(data)]))
        rec.log_text("done")
    rec.close()  # idempotent
    assert logged == 10
    assert path.is_file() and path.stat().st_size > 0
    verify_recording(path)

    ents = entities(path)
    bodies = ["link0", "link7", "hand", "left_finger", "object_0"]
    assert {f"/world/bodies/{b}" for b in bodies} <= ents
    assert "/world/bodies/object_0/object_0_geom" in ents
    assert "/world/bodies/world/table" in ents and "/world/bodies/world/floor" in ents
    assert {"/metrics/gripper_opening", "/world/obb/edges", "/world/screw/arrow"} <= ents
    # Collision geoms (group 3) are not drawn: link0 has 11 visual meshes and 1 collision mesh.
    m = scene.model
    n_visual = sum(
        1 for g in range(m.ngeom) if m.geom_bodyid[g] == m.body("link0").id and m.geom_group[g] == 2
    )
    assert sum(e.startswith("/world/bodies/link0/") for e in ents) == n_visual


def test_verify_rejects_a_broken_file(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not an rrd file")
    with pytest.raises(RuntimeError, match="verify"):
        verify_recording(bad)
    with pytest.raises(RuntimeError):
        verify_recording(tmp_path / "missing.rrd")


def test_a_scene_recording_names_objects_and_overlays_plan_and_pivot(tmp_path, entities):
    # One slip rollout written through run_scene: the blueprint is sent with the recording, and
    # the per-object series are named after the object and hold planned and actual heights.
    obj = ObjectSpec.cuboid(*SIZE)
    path = tmp_path / "scene.rrd"
    result = run_scene(
        [PlacedObject(obj, lying_pose(obj, 30, [0.5, 0.1]))], mode="slip", rrd_path=path
    )
    assert result.objects[0].metrics is not None and result.objects[0].metrics.success
    verify_recording(path)
    ents = entities(path)
    series = "/metrics/object_0_cuboid"
    assert {f"{series}/height_planned_m", f"{series}/height_actual_m"} <= ents
    assert "/metrics/gripper/opening_m" in ents
    assert any(e.startswith("/world/plan/object_0_cuboid/screw_axis") for e in ents)
    assert "/blueprint_panel" in ents  # the layout travels with the recording
    rec = RolloutRecorder(result.scene, tmp_path / "other.rrd")
    assert rec.object_name(0) == "object_0_cuboid"
    assert isinstance(rec.blueprint(), rrb.Blueprint)
    rec.close()
