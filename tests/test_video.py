"""Offscreen video on a machine without a display, whatever MUJOCO_GL said beforehand."""

import os
import subprocess
import sys

import pytest

from reorient.config import select_offscreen_gl

# Renders a few frames in a fresh process, after the same GL choice ``python -m reorient`` makes
# before anything imports MuJoCo.
SCRIPT = """
import sys
from reorient.config import select_offscreen_gl
print("MUJOCO_GL", select_offscreen_gl())
import mujoco
from reorient.geometry.objects import ObjectSpec
from reorient.rollout.video import VideoRecorder
from reorient.sim.sampling import lying_pose
from reorient.sim.scene import build_scene
obj = ObjectSpec.cuboid(0.05, 0.06, 0.16)
scene = build_scene([obj], [lying_pose(obj, 30, [0.5, 0.1])])
data = scene.make_data()
video = VideoRecorder(scene, sys.argv[1], fps=50, width=160, height=120)
for _ in range(50):  # 0.1 s of simulated time: frames at 0, 0.02, ..., 0.1 s
    mujoco.mj_step(scene.model, data)
    video(data)
video.close()
print("frames", video.frames)
"""


@pytest.mark.parametrize("backend", ["", "glfw"])
def test_video_renders_without_a_display(tmp_path, backend):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = backend
    path = tmp_path / "clip.mp4"
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(path)], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "MUJOCO_GL egl" in out.stdout and "frames 6" in out.stdout
    assert path.stat().st_size > 1000


def test_gl_choice_keeps_explicit_offscreen_backends_and_displays():
    assert select_offscreen_gl({"MUJOCO_GL": "osmesa"}) == "osmesa"
    headless = {"MUJOCO_GL": "glfw"}
    assert select_offscreen_gl(headless) == "egl" and headless["MUJOCO_GL"] == "egl"
    if sys.platform.startswith("linux"):
        with_display = {"MUJOCO_GL": "glfw", "DISPLAY": ":0"}
        assert select_offscreen_gl(with_display) == "glfw"


def test_python_m_reorient_chooses_the_backend_before_mujoco_loads():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    code = (
        "import os, sys; import reorient.__main__; "
        "import mujoco.rendering.classic.gl_context as g; "
        "print(os.environ['MUJOCO_GL'], g.GLContext.__module__)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["egl", "mujoco.egl"]
